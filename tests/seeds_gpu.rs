//! The shaders' seed reconstruction (shaders/include/seeds.glsl) against the CPU.

mod common;

use rptam::seeds::{self, SeedSet};

#[test]
fn shader_reconstructs_every_seed_exactly() {
    let ctx = common::validated_context();
    // N = 4 and 16 exercise the replicated single word, 64 and 256 several words,
    // 1024 the largest set.
    let sets: Vec<SeedSet> = (1..=5)
        .map(|k| SeedSet::random_de_bruijn(k, 1000 + u64::from(k)).unwrap())
        .collect();
    let results = rptam::seed_gpu::reconstruct_on_gpu(&ctx, &sets).expect("seed check");
    common::assert_validation_clean(&ctx);
    let packed = rptam::seed_gpu::PackedSeeds::new(&sets);
    let table = &packed.table;
    for (l, (set, gpu)) in sets.iter().zip(&results).enumerate() {
        let offset = packed.table_offset(l) as usize;
        assert_eq!(gpu.len(), set.len());
        for (i, r) in gpu.iter().enumerate() {
            let w = set.window32(i);
            assert_eq!(
                [r.window_u, r.window_v],
                w,
                "N={} seed {i}: windows",
                set.len()
            );
            let surv = set.survivor_bits(i);
            assert_eq!(
                r.survivor,
                u32::from(surv[0]) | u32::from(surv[1]) << 1,
                "N={} seed {i}: survivor",
                set.len()
            );
            let want = [seeds::window_to_f32(w[0]), seeds::window_to_f32(w[1])];
            assert_eq!(r.position, want, "N={} seed {i}: position", set.len());
            // The hatching pass's seed table holds exactly the same.
            let entry = table[offset + i];
            assert_eq!(
                [entry[0], entry[1]],
                r.position,
                "N={} seed {i}: table position",
                set.len()
            );
            assert_eq!(
                [entry[2] as u32, entry[3] as u32],
                [u32::from(surv[0]), u32::from(surv[1])],
                "table survivor"
            );
            // And within 2^-24 of the exact coordinate.
            let exact = set.seed_f64(i);
            for (got, want) in r.position.iter().zip(exact) {
                assert!((f64::from(*got) - want).abs() <= 1.0 / 16_777_216.0);
            }
        }
    }
}

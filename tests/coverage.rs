//! The coverage texture: GPU against the CPU mirror (exactly), conservativeness
//! against an independent f64 stroke evaluation, and parameter errors.

mod common;

use rptam::coverage::{self, reference, CoverageDesc, CoveragePlan};
use rptam::seeds::SeedSet;
use rptam::style::{LayerStyle, Style};

fn style(seeds: u32, angles: &[f64], stroke_px: [f64; 2], density: f64, rng: u64) -> Style {
    let order = rptam::seeds::order_for_count(u64::from(seeds)).unwrap();
    Style {
        density,
        layers: angles
            .iter()
            .enumerate()
            .map(|(i, &angle_deg)| LayerStyle {
                seeds: SeedSet::random_de_bruijn(order, rng + i as u64).unwrap(),
                angle_deg,
                stroke_px,
                tone_range: [0.0, 1.0],
                stroke: rptam::stroke::StrokeSource::Pencil,
            })
            .collect(),
    }
}

fn sets(style: &Style) -> Vec<SeedSet> {
    style.layers.iter().map(|l| l.seeds.clone()).collect()
}

#[test]
fn gpu_matches_cpu_reference_exactly() {
    let ctx = common::validated_context();
    let angles = [0.0, 30.0, 45.0, 90.0, 17.3, 121.7];
    let cases = [
        // (seeds, stroke, F, resolution, list words)
        (16u32, [30.0, 2.0], 1.0 / 96.0, 64u32, 8u32),
        (64, [30.0, 2.0], 1.0 / 96.0, 64, 8),
        (64, [12.0, 4.0], 1.0 / 64.0, 32, 3),
        (256, [30.0, 2.0], 1.0 / 96.0, 128, 8),
        (256, [40.0, 3.0], 1.0 / 96.0, 16, 8), // long lists: many overflow texels
        (4, [10.0, 10.0], 1.0 / 32.0, 8, 2),
        (1024, [20.0, 1.5], 1.0 / 128.0, 64, 12),
    ];
    for (i, &(n, stroke, density, resolution, list_words)) in cases.iter().enumerate() {
        let style = style(n, &angles, stroke, density, 50 + i as u64);
        let plan = CoveragePlan::new(
            &style,
            &CoverageDesc {
                resolution,
                list_words,
            },
        )
        .unwrap();
        let cpu = reference::build(&plan, &sets(&style));
        let gpu = coverage::build_on_gpu(&ctx, plan.clone()).unwrap();
        let label =
            format!("N={n} stroke={stroke:?} F={density} res={resolution} words={list_words}");
        let differing = cpu
            .masks
            .iter()
            .zip(&gpu.data.masks)
            .filter(|(a, b)| a != b)
            .count();
        assert_eq!(differing, 0, "{label}: {differing} mask words differ");
        assert_eq!(cpu.lists, gpu.data.lists, "{label}: lists");
        assert_eq!(cpu.stats, gpu.data.stats, "{label}: stats");
        // Lists decode to exactly the set bits of the masks, sorted.
        for l in 0..plan.layers.len() {
            for texel in [
                0,
                1,
                (resolution * resolution / 2) as usize,
                (resolution * resolution - 1) as usize,
            ] {
                let ids = coverage::texel_ids(&plan, l, texel, &gpu.data.masks, &gpu.data.lists);
                assert!(ids.windows(2).all(|w| w[0] < w[1]), "{label}: sorted");
            }
        }
        assert!(
            gpu.data.stats.iter().any(|s| s.total_ids > 0),
            "{label}: something is covered"
        );
    }
    common::assert_validation_clean(&ctx);
}

/// The random points of [`coverage_is_conservative`]'s cases: 4000 points of three
/// draws each per case, one sequence over the cases (case `k` starts `12000 k`
/// draws in).
fn conservative_points(case: usize) -> impl FnMut() -> f64 {
    let mut rng = 0x1234_5678_9abc_def0_u64;
    let mut next = move || {
        rng ^= rng << 13;
        rng ^= rng >> 7;
        rng ^= rng << 17;
        (rng >> 11) as f64 / (1u64 << 53) as f64
    };
    for _ in 0..case * 3 * 4000 {
        next();
    }
    next
}

/// Independent of the footprint code: evaluate the stroke coordinates of docs/method.md
/// section 4 in f64 at random points and levels; every seed whose stroke covers the
/// point must be listed in the point's texel. One test per case (`case` 0, 1, 2), so
/// that they run in parallel.
fn coverage_is_conservative(case: usize) {
    let ctx = common::validated_context();
    let mut next = conservative_points(case);
    let cases = [
        (16u32, [30.0, 2.0], 1.0 / 96.0, 32u32),
        (64, [30.0, 2.0], 1.0 / 96.0, 64),
        (256, [24.0, 3.0], 1.0 / 80.0, 128),
    ];
    {
        let (n, stroke, density, resolution) = cases[case];
        let style = style(n, &[0.0, 33.0, 45.0, 90.0, 161.0], stroke, density, 7);
        let plan = CoveragePlan::new(
            &style,
            &CoverageDesc {
                resolution,
                list_words: 6,
            },
        )
        .unwrap();
        let gpu = coverage::build_on_gpu(&ctx, plan.clone()).unwrap();
        let mut hits = 0;
        for _ in 0..4000 {
            let x = [next(), next()];
            let m = next();
            let scale = 2f64.powf(m) * style.density;
            let texel = (x[1] * f64::from(resolution)) as usize * resolution as usize
                + (x[0] * f64::from(resolution)) as usize;
            for (l, layer) in style.layers.iter().enumerate() {
                let ids = coverage::texel_ids(&plan, l, texel, &gpu.data.masks, &gpu.data.lists);
                let (s, c) = layer.angle_deg.to_radians().sin_cos();
                for i in 0..layer.seeds.len() {
                    let seed = layer.seeds.seed_f64(i);
                    let o = [0, 1].map(|k| (x[k] - seed[k] + 0.5).rem_euclid(1.0) - 0.5);
                    let z = [
                        (c * o[0] + s * o[1]) / (scale * layer.stroke_px[0]) + 0.5,
                        (-s * o[0] + c * o[1]) / (scale * layer.stroke_px[1]) + 0.5,
                    ];
                    if (0.0..=1.0).contains(&z[0]) && (0.0..=1.0).contains(&z[1]) {
                        hits += 1;
                        assert!(ids.contains(&(i as u32)), "N={n} layer {l}: seed {i} covers {x:?} at m={m} but texel {texel} lists {ids:?}");
                    }
                }
            }
        }
        assert!(
            hits > 1000,
            "the sampling must actually hit strokes ({hits})"
        );
    }
    common::assert_validation_clean(&ctx);
}

#[test]
fn coverage_is_conservative_16_seeds() {
    coverage_is_conservative(0);
}

#[test]
fn coverage_is_conservative_64_seeds() {
    coverage_is_conservative(1);
}

#[test]
fn coverage_is_conservative_256_seeds() {
    coverage_is_conservative(2);
}

#[test]
fn oversized_strokes_are_refused_with_a_clear_error() {
    let style = style(16, &[0.0], [80.0, 2.0], 1.0 / 96.0, 1);
    let err = CoveragePlan::new(&style, &CoverageDesc::default())
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("layer 0 stroke size") && err.contains("density F"),
        "{err}"
    );
    let err = CoveragePlan::new(
        &style,
        &CoverageDesc {
            resolution: 48,
            list_words: 8,
        },
    )
    .unwrap_err()
    .to_string();
    assert!(err.contains("power of two"), "{err}");
}

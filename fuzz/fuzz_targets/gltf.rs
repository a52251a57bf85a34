//! The glTF/GLB loader on arbitrary bytes (no GPU): errors, never a panic, and a
//! loaded model is finite with indices in range and whole texture images. Buffer
//! URIs resolve inside an empty folder, so only `data:` URIs and the GLB chunk supply
//! data.
#![no_main]

use libfuzzer_sys::fuzz_target;
use rptam::model::{gltf_load::load_bytes, Charts, LoadOptions};

fuzz_target!(|data: &[u8]| {
    let folder = std::env::temp_dir().join("rptam-fuzz-empty");
    let _ = std::fs::create_dir_all(&folder);
    let options = LoadOptions {
        charts: if data.first().is_some_and(|b| b & 1 == 1) {
            Charts::Always
        } else {
            Charts::Auto
        },
        allow_outside_folder: false,
        // Well under libFuzzer's default RSS limit (2 GB).
        memory_limit: 256 << 20,
    };
    if let Ok(model) = load_bytes("fuzz.gltf", data, false, &folder, &options) {
        let v = &model.mesh.vertices;
        assert!(model.mesh.indices.len() % 3 == 0);
        assert!(model.mesh.indices.iter().all(|&i| (i as usize) < v.len()));
        assert!(v.iter().all(|v| v
            .position
            .iter()
            .chain(&v.normal)
            .chain(&v.uv)
            .chain(&v.color)
            .chain(&v.material_uv)
            .all(|x| x.is_finite())));
        if let Some(t) = &model.textures {
            assert!(t.check("fuzz.gltf").is_ok());
        }
    }
});

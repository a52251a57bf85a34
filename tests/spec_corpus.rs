//! The spec-valid corpus (`tests/corpus/valid/`, written by `tests/corpus/generate.py`):
//! files the glTF 2.0 specification allows and rptam once refused (accessors without
//! `bufferView`, integers written as `1.0`, GLBs without or with a shorter BIN chunk,
//! unused buffers, a texture whose image an extension supplies, images in buffer
//! views, 16-bit PNGs). Each renders on the GPU under validation, its model in view,
//! and agrees with the f64 reference.

mod common;

use std::path::PathBuf;

use glam::{DMat4, DVec3};
use rptam::camera::{Camera, Lens};
use rptam::hatch::{HatchSettings, Renderer};
use rptam::reference::ReferenceMesh;
use rptam::scene::{Scene, SceneSource};
use rptam::style::Style;

const W: u32 = 64;
const H: u32 = 48;

#[test]
fn every_spec_valid_file_renders() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/corpus/valid");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "gltf" || e == "glb"))
        .collect();
    files.sort();
    assert!(files.len() >= 10, "{files:?}");
    let ctx = common::validated_context();
    let mut renderer = Renderer::new(&ctx, W, H).unwrap();
    let style = Style::cross_hatch(16, 2, 1).unwrap();
    let settings = HatchSettings::default();
    for path in &files {
        let label = path.file_name().unwrap().to_string_lossy().to_string();
        let scene = Scene::load(&SceneSource::Gltf {
            path: path.clone(),
            options: Default::default(),
        })
        .unwrap_or_else(|e| panic!("{label}: {e}"));
        let lens = Lens {
            fov_y: 40f64.to_radians(),
            near: 0.1,
            far: 10.0,
        };
        let (centre, radius) = scene.bounding_sphere();
        let target = centre.to_array();
        let (eye, near, far) =
            rptam::model::frame_camera(target, radius, lens.fov_y, f64::from(W) / f64::from(H));
        let lens = Lens { near, far, ..lens };
        let camera = Camera::look_at(
            DVec3::from_array(eye),
            DVec3::from_array(target),
            DVec3::Z,
            &lens,
            W,
            H,
        );
        let mesh = common::Uploaded::new(&ctx, &scene.mesh, scene.textures.as_ref(), &label);
        let draw = mesh.draw();
        let gpu = renderer
            .render(&ctx, &draw, &style, &camera, &settings)
            .unwrap()
            .image;
        let reference = ReferenceMesh::new(&scene.mesh, DMat4::IDENTITY)
            .unwrap()
            .with_textures(scene.textures.clone())
            .render(&style, renderer.stroke_textures(), &settings, &camera);
        let covered = reference.covered.iter().filter(|&&c| c).count();
        assert!(
            covered > (W * H / 20) as usize,
            "{label}: the model covers {covered} pixels"
        );
        let cmp = common::compare_with_reference("spec_corpus", &label, &gpu, &reference);
        println!("{label}: {covered} pixels covered, {cmp:?}");
        assert!(common::within_tolerance(&cmp), "{label}: {cmp:?}");
        common::assert_validation_clean(&ctx);
    }
    renderer.destroy(&ctx);
}

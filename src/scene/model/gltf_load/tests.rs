//! Unit tests of the loader's helpers.

use glam::{DVec2, DVec3};

use super::*;

#[test]
fn tangent_frame_of_a_mapped_quad() {
    // P = (2u, 3v, 0) over two triangles.
    let positions = [
        DVec3::ZERO,
        DVec3::new(2.0, 0.0, 0.0),
        DVec3::new(0.0, 3.0, 0.0),
        DVec3::new(2.0, 3.0, 0.0),
    ];
    let uvs = [DVec2::ZERO, DVec2::X, DVec2::Y, DVec2::ONE];
    let (tu, tv) = tangent_frame(&positions, &uvs, &[[0, 1, 2], [2, 1, 3]]);
    for k in 0..4 {
        assert!(
            (tu[k] - DVec3::new(2.0, 0.0, 0.0)).length() < 1e-12,
            "{tu:?}"
        );
        assert!(
            (tv[k] - DVec3::new(0.0, 3.0, 0.0)).length() < 1e-12,
            "{tv:?}"
        );
    }
    // Degenerate UVs: zero, not NaN.
    let (tu, tv) = tangent_frame(&positions, &[DVec2::ZERO; 4], &[[0, 1, 2]]);
    assert!(tu.iter().chain(&tv).all(|v| *v == DVec3::ZERO));
}

#[test]
fn strips_and_fans() {
    assert_eq!(
        triangulate(Mode::TriangleStrip, &[0, 1, 2, 3]),
        vec![[0, 1, 2], [2, 1, 3]]
    );
    assert_eq!(
        triangulate(Mode::TriangleFan, &[0, 1, 2, 3]),
        vec![[1, 2, 0], [2, 3, 0]]
    );
    assert_eq!(triangulate(Mode::Triangles, &[0, 1, 2, 3]), vec![[0, 1, 2]]);
    assert_eq!(
        triangulate(Mode::TriangleStrip, &[0, 1, 1, 2]),
        Vec::<[usize; 3]>::new()
    );
    assert!(triangulate(Mode::TriangleStrip, &[0]).is_empty());
}

#[test]
fn glb_container_errors() {
    assert!(split_glb(b"glTF").unwrap_err().contains("truncated GLB"));
    assert!(split_glb(b"glTX\x02\0\0\0\x0c\0\0\0")
        .unwrap_err()
        .contains("bad magic"));
    assert!(split_glb(b"glTF\x01\0\0\0\x0c\0\0\0")
        .unwrap_err()
        .contains("version 1"));
    assert!(split_glb(b"glTF\x02\0\0\0\x04\0\0\0")
        .unwrap_err()
        .contains("shorter than the header"));
    assert!(split_glb(b"glTF\x02\0\0\0\x0c\0\0\0")
        .unwrap_err()
        .contains("no JSON chunk"));
    let mut glb = b"glTF\x02\0\0\0\x18\0\0\0\xff\xff\xff\xffJSON".to_vec();
    glb.extend_from_slice(b"{}  ");
    assert!(split_glb(&glb).unwrap_err().contains("chunk 0"));
    assert_eq!(percent_decode("a%20b.bin").as_deref(), Some("a b.bin"));
    assert_eq!(percent_decode("%FF"), None);
    assert_eq!(percent_decode("100%").as_deref(), Some("100%"));
}

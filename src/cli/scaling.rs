//! `rptam bench --scaling`: how load time, memory and frame time grow with the
//! triangle count, on the teapot and on a generated torus of the same counts.
//!
//! Per mesh and size: the load (tessellation, the f64 world mesh with its BVH, the
//! view mesh's upload), peak CPU memory (the growth of the process's VmHWM over the
//! size, after resetting it through /proc/self/clear_refs) and the bytes of every
//! copy the camera-relative path holds, counted from its lists' capacities (the
//! world mesh, the view mesh until its upload) and from the allocator (the view
//! mesh's GPU buffers), the view mesh's build and upload, the view step of a frame
//! with a still camera (drawn again), along an orbit with a zoom and along a
//! close orbit that clips and culls (as the renderer does it: the moved view
//! written into the buffers it holds; and with its reuse off: built and
//! uploaded, alternated), and
//! the floor, TAM and C64 (with and without the depth pre-pass) hatching passes,
//! all drawing the view mesh as a tool does (the scene's mesh is freed once the
//! world mesh is built). Variants alternate within each repeat so
//! that load from other processes hits them alike; medians are reported.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{bail, Context as _};
use clap::Args;
use glam::DMat4;
use rptam::baseline::{tam::TamDesc, BaselineKind, BaselineRenderer};
use rptam::gpu::Context;
use rptam::hatch::{HatchSettings, Renderer};
use rptam::mesh::Mesh;
use rptam::scene::mesh::Overdraw;
use rptam::scene::{Scene, SceneSource};
use rptam::style::Style;
use rptam::view_mesh::{ViewCounts, WorldMesh, WorldMeshBytes};
use serde::Serialize;

use super::GpuArgs;

/// The scaling report's options (part of `rptam bench`).
#[derive(Args, Debug)]
pub struct ScalingArgs {
    /// Instead of Table 1: the scaling report (markdown on stdout, everything with
    /// --json): per mesh and size, load time, CPU and GPU bytes per triangle, the
    /// view mesh's build and upload, and the floor, TAM and C64 with and without the
    /// depth pre-pass.
    #[arg(long, conflicts_with_all = ["sweep", "plot", "replot", "cost_model"])]
    scaling: bool,
    /// Tessellation levels of the scaling report, each 1 to 256: the teapot has
    /// about 64 L^2 triangles at level L (16: 16k, 64: 262k, 128: 1M, 256: 4M), the
    /// torus exactly that many.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "16,64,128",
        value_name = "LEVELS",
        requires = "scaling"
    )]
    scaling_levels: Vec<u32>,
    /// Meshes of the scaling report (comma-separated: teapot, torus).
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "teapot,torus",
        value_name = "MESHES",
        requires = "scaling"
    )]
    scaling_meshes: Vec<String>,
}

impl ScalingArgs {
    /// Whether the scaling report was asked for.
    pub fn requested(&self) -> bool {
        self.scaling
    }
}

/// The scene of Table 1's rows: the glTF `model` if given, else the teapot at
/// tessellation `level` (1 to 256).
pub fn bench_scene(
    model: Option<&Path>,
    gltf: &super::GltfArgs,
    level: u32,
    memory_limit: u64,
) -> anyhow::Result<Scene> {
    super::check_range("--tessellation", level, 1, 256, "")?;
    let source = match model {
        Some(path) => SceneSource::Gltf {
            path: path.to_path_buf(),
            options: gltf.load_options(memory_limit),
        },
        None => SceneSource::Teapot { level },
    };
    Ok(Scene::load(&source)?)
}

/// One mesh at one size.
#[derive(Clone, Debug, Serialize)]
struct SizeReport {
    mesh: String,
    level: u32,
    triangles: usize,
    vertices: usize,
    /// Building the model's mesh (tessellation), ms.
    load_mesh_ms: f64,
    /// The f64 world mesh and its BVH, ms.
    load_world_ms: f64,
    /// Uploading the view mesh of the framing view, ms.
    load_upload_ms: f64,
    /// The scene's mesh as loaded (the world mesh is built from it; freed then, not
    /// counted).
    scene_mesh_bytes: usize,
    /// Counted CPU bytes: the world mesh (per list), the view mesh of the framing
    /// view (held until its upload).
    cpu_world_bytes: WorldMeshBytes,
    cpu_view_bytes: usize,
    /// Counted GPU bytes (allocator): the view mesh.
    gpu_view_bytes: u64,
    /// All counted bytes (CPU and GPU) per triangle: every copy the
    /// camera-relative path holds.
    counted_bytes_per_triangle: f64,
    /// The most bytes the renderer held for the view mesh after a close camera
    /// (`Renderer::view_bytes`: what it keeps of the last moved view and its
    /// buffers as allocated, with their room to grow).
    renderer_view_bytes_close: u64,
    /// Those and the world mesh per triangle: what the camera-relative path
    /// holds between the close frames.
    held_close_bytes_per_triangle: f64,
    /// Growth of the process's peak resident memory over this size, bytes (None
    /// where /proc has no VmHWM).
    peak_rss_growth_bytes: Option<u64>,
    /// The view mesh's triangles at the framing view.
    view_triangles: usize,
    /// Its overdraw estimate, and whether the pre-pass pays by it (C64's layers).
    view_overdraw: Overdraw,
    prepass_pays: bool,
    /// Medians over the repeats, ms: the view mesh built and uploaded at the
    /// framing view (a rebuild forced in each repeat).
    view_build_ms: f64,
    view_upload_ms: f64,
    /// The view step of a frame ([`Renderer::prepare_world`]) with a still camera
    /// (the view mesh it has is drawn again) and along an orbit and zoom (a new
    /// camera in every repeat: built and uploaded), ms.
    view_still_ms: f64,
    view_moving_ms: f64,
    /// The moving view step with the renderer's reuse off
    /// ([`Renderer::set_view_reuse`]): built and uploaded in every frame, as
    /// before the positions-only path; alternated with the other in each repeat.
    view_moving_rebuilt_ms: f64,
    /// The same four (forced build, still, moving, moving rebuilt) in the main
    /// thread's CPU time, ms (none where the clock is missing): on a loaded
    /// machine the wall time of a short build is mostly the wait for a core.
    view_build_cpu_ms: Option<f64>,
    view_still_cpu_ms: Option<f64>,
    view_moving_cpu_ms: Option<f64>,
    view_moving_rebuilt_cpu_ms: Option<f64>,
    /// View meshes built over the still and over the moving repeats (reuse on).
    view_builds_still: u64,
    view_builds_moving: u64,
    /// Moving frames drawn by writing a moved view into the buffers held
    /// ([`Renderer::view_moves`]).
    view_moves_moving: u64,
    /// The same along a close orbit with a zoom (3 octaves in: clipped, cut and
    /// culled), after the previous close camera: as the renderer does it and
    /// with its reuse off, ms, and in CPU ms.
    view_close_ms: f64,
    view_close_rebuilt_ms: f64,
    view_close_cpu_ms: Option<f64>,
    view_close_rebuilt_cpu_ms: Option<f64>,
    /// The C64 pass (pre-pass as the estimate decides) at those close cameras.
    c64_close_ms: f64,
    /// View meshes built and moved views written over the close repeats.
    view_builds_close: u64,
    view_moves_close: u64,
    /// The counts of the last close view mesh.
    view_close_counts: ViewCounts,
    /// Clusters of the world mesh.
    clusters: usize,
    floor_ms: f64,
    tam_ms: f64,
    c64_prepass_ms: f64,
    c64_no_prepass_ms: f64,
    /// The C64 images with and without the pre-pass are bit-identical.
    prepass_identical: bool,
}

/// The process's (VmHWM, VmRSS) in bytes.
fn memory_status() -> Option<(u64, u64)> {
    let text = std::fs::read_to_string("/proc/self/status").ok()?;
    let field = |name: &str| -> Option<u64> {
        let line = text.lines().find(|l| l.starts_with(name))?;
        let kb: u64 = line[name.len()..]
            .trim()
            .trim_end_matches("kB")
            .trim()
            .parse()
            .ok()?;
        Some(kb * 1024)
    };
    Some((field("VmHWM:")?, field("VmRSS:")?))
}

/// Resets VmHWM to the current RSS (Linux: "5" to clear_refs); false where that
/// is not possible, so a peak cannot be attributed to one size.
fn reset_peak() -> bool {
    std::fs::write("/proc/self/clear_refs", "5").is_ok()
}

fn gpu_allocated(ctx: &Context) -> u64 {
    ctx.allocator().generate_report().total_allocated_bytes
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v.get(v.len() / 2).copied().unwrap_or(f64::NAN)
}

fn ms_since(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}

/// Runs the scaling report: `frames` repeats per size at `resolution`.
pub fn run(
    gpu: &GpuArgs,
    args: &ScalingArgs,
    frames: u32,
    resolution: (u32, u32),
    json: Option<&PathBuf>,
) -> anyhow::Result<()> {
    for &level in &args.scaling_levels {
        super::check_range("--scaling-levels", level, 1, 256, "")?;
    }
    for m in &args.scaling_meshes {
        if m != "teapot" && m != "torus" {
            bail!("invalid --scaling-meshes {m:?}: expected teapot or torus");
        }
    }
    let (w, h) = resolution;
    let load_before = super::measure::load_average();
    let ctx = gpu.context()?;
    let style16 = Style::cross_hatch(16, 4, 1)?;
    let style64 = Style::cross_hatch(64, 4, 1)?;
    // SAFETY: every submission that uses them is waited for (the renderers wait).
    let mut renderer = unsafe { rptam::gpu::Scoped::new(&ctx, Renderer::new(&ctx, w, h)?) };
    // SAFETY: as above.
    let mut baselines = unsafe {
        rptam::gpu::Scoped::new(
            &ctx,
            BaselineRenderer::new(&ctx, w, h, &TamDesc::default())?,
        )
    };
    let mut reports = Vec::new();
    for mesh_name in &args.scaling_meshes {
        for &level in &args.scaling_levels {
            eprintln!("scaling: {mesh_name} level {level}");
            let report = measure(
                &ctx,
                &mut renderer,
                &mut baselines,
                (&style16, &style64),
                mesh_name,
                level,
                (w, h, frames),
            )
            .with_context(|| format!("{mesh_name} at level {level}"))?;
            reports.push(report);
        }
    }
    super::check_validation(&ctx)?;
    let load_after = super::measure::load_average();
    let info = ctx.info();
    let profile = if cfg!(debug_assertions) {
        "dev"
    } else {
        "release"
    };
    println!(
        "Scaling at {w}x{h}, median of {frames} alternating repeats, {profile} profile, on {} ({}: {})\n",
        info.name, info.driver_name, info.driver
    );
    println!("| mesh | triangles | load ms (mesh + world + view upload) | counted B/tri (world, CPU view; GPU view) | scene mesh B/tri (freed) | peak RSS growth B/tri | view build ms | view upload ms | floor ms | TAM ms | C64 ms | C64 no pre-pass ms | no pre-pass / pre-pass |");
    println!("|---|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    for r in &reports {
        let t = r.triangles.max(1) as f64;
        let peak = r
            .peak_rss_growth_bytes
            .map_or("-".into(), |b| format!("{:.0}", b as f64 / t));
        println!(
            "| {} | {} | {:.0} + {:.0} + {:.0} | {:.0} ({:.0}, {:.0}; {:.0}) | {:.0} | {peak} | {:.1} | {:.1} | {:.1} | {:.1} | {:.1} | {:.1} | {:.2}{} |",
            r.mesh,
            r.triangles,
            r.load_mesh_ms,
            r.load_world_ms,
            r.load_upload_ms,
            r.counted_bytes_per_triangle,
            r.cpu_world_bytes.total() as f64 / t,
            r.cpu_view_bytes as f64 / t,
            r.gpu_view_bytes as f64 / t,
            r.scene_mesh_bytes as f64 / t,
            r.view_build_ms,
            r.view_upload_ms,
            r.floor_ms,
            r.tam_ms,
            r.c64_prepass_ms,
            r.c64_no_prepass_ms,
            r.c64_no_prepass_ms / r.c64_prepass_ms,
            if r.prepass_identical { "" } else { " (images differ!)" },
        );
    }
    println!("\nThe view step per frame (`Renderer::prepare_world`) with a still camera (the view mesh drawn again) and along an orbit with a zoom (a new camera after the still one: as the renderer does it, the moved view written into the buffers it holds, and with its reuse off, built and uploaded, alternated), wall ms and the main thread's CPU ms, and its share of the frame (view + C64; wall, and CPU ms against the C64 wall); view meshes built and moved views written over the repeats; the forced rebuild's build alone in CPU ms:\n");
    println!("| mesh | triangles | still ms (CPU) | still share | builds | moving ms (CPU) | moving share (CPU) | builds + rewrites | moving rebuilt ms (CPU) | rebuilt share (CPU) | forced build CPU ms |");
    println!("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    let cpu = |v: Option<f64>| v.map_or("-".into(), |ms| format!("{ms:.3}"));
    for r in &reports {
        let share = |v: f64| 100.0 * v / (v + r.c64_prepass_ms);
        let cpu_share = |v: Option<f64>| v.map_or("-".into(), |ms| format!("{:.2}%", share(ms)));
        println!(
            "| {} | {} | {:.3} ({}) | {:.3}% | {} | {:.1} ({}) | {:.2}% ({}) | {} + {} | {:.1} ({}) | {:.1}% ({}) | {} |",
            r.mesh,
            r.triangles,
            r.view_still_ms,
            cpu(r.view_still_cpu_ms),
            share(r.view_still_ms),
            r.view_builds_still,
            r.view_moving_ms,
            cpu(r.view_moving_cpu_ms),
            share(r.view_moving_ms),
            cpu_share(r.view_moving_cpu_ms),
            r.view_builds_moving,
            r.view_moves_moving,
            r.view_moving_rebuilt_ms,
            cpu(r.view_moving_rebuilt_cpu_ms),
            share(r.view_moving_rebuilt_ms),
            cpu_share(r.view_moving_rebuilt_cpu_ms),
            cpu(r.view_build_cpu_ms),
        );
    }
    println!("\nThe view step along a close orbit with a zoom (3 octaves in: clipped, cut and culled; each camera after the previous one), as the renderer does it and with its reuse off, wall ms and the main thread's CPU ms, and its share of the frame (view + C64 at the close camera; wall, and CPU ms against the C64 wall); view meshes built and moved views written over the repeats; the last close view's triangles, clipped, its pieces' vertices (clipped, cut or given their own UV origins), and clusters decided by spheres and tested; the bytes held between close frames per triangle (the world mesh and `Renderer::view_bytes`: what it keeps of the last moved view and its buffers as allocated):\n");
    println!("| mesh | triangles | close ms (CPU) | close share (CPU) | builds + writes | close rebuilt ms (CPU) | rebuilt share (CPU) | C64 close ms | drawn, clipped, piece vertices | clusters by sphere, tested, all | held B/tri (world + renderer) |");
    println!("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    for r in &reports {
        let share = |v: f64| 100.0 * v / (v + r.c64_close_ms);
        let cpu_share = |v: Option<f64>| v.map_or("-".into(), |ms| format!("{:.2}%", share(ms)));
        let c = r.view_close_counts;
        println!(
            "| {} | {} | {:.1} ({}) | {:.2}% ({}) | {} + {} | {:.1} ({}) | {:.1}% ({}) | {:.1} | {}, {}, {} | {}, {}, {} | {:.0} ({:.0} + {:.0}) |",
            r.mesh,
            r.triangles,
            r.view_close_ms,
            cpu(r.view_close_cpu_ms),
            share(r.view_close_ms),
            cpu_share(r.view_close_cpu_ms),
            r.view_builds_close,
            r.view_moves_close,
            r.view_close_rebuilt_ms,
            cpu(r.view_close_rebuilt_cpu_ms),
            share(r.view_close_rebuilt_ms),
            cpu_share(r.view_close_rebuilt_cpu_ms),
            r.c64_close_ms,
            c.triangles,
            c.clipped,
            c.piece_vertices,
            c.sphere_clusters,
            c.tested_clusters,
            r.clusters,
            r.held_close_bytes_per_triangle,
            r.cpu_world_bytes.total() as f64 / r.triangles.max(1) as f64,
            r.renderer_view_bytes_close as f64 / r.triangles.max(1) as f64,
        );
    }
    println!("\nWorld mesh bytes per triangle (model vertices, f64 positions, triangles, footprints, BVH):\n");
    for r in &reports {
        let t = r.triangles.max(1) as f64;
        let b = r.cpu_world_bytes;
        println!(
            "- {} {}: {:.0}, {:.0}, {:.0}, {:.0}, {:.0}",
            r.mesh,
            r.triangles,
            b.source as f64 / t,
            b.positions as f64 / t,
            b.triangles as f64 / t,
            b.footprints as f64 / t,
            b.bvh as f64 / t
        );
    }
    println!("\nThe view mesh's overdraw estimate (fragments and covered pixels, depth complexity; whether the pre-pass pays by it):\n");
    for r in &reports {
        let o = r.view_overdraw;
        println!(
            "- {} {}: {:.0} fragments over {:.0} pixels, {:.2}; {}",
            r.mesh,
            r.triangles,
            o.fragments,
            o.covered,
            o.depth_complexity(),
            if r.prepass_pays {
                "pays"
            } else {
                "does not pay"
            }
        );
    }
    if let Some(l) = load_before.zip(load_after) {
        println!(
            "\nLoad average (1, 5, 15 min) before: {:?}, after: {:?}",
            l.0, l.1
        );
    }
    if let Some(path) = json {
        let doc = serde_json::json!({
            "device": info.name, "driver": info.driver, "driver_name": info.driver_name,
            "profile": profile, "resolution": [w, h], "frames": frames,
            "load_average": {"before": load_before, "after": load_after},
            "scaling": reports,
        });
        super::interrupt::write(path, serde_json::to_string_pretty(&doc)?.as_bytes())?;
    }
    if let Some(r) = reports.iter().find(|r| !r.prepass_identical) {
        bail!(
            "{} at {} triangles: the C64 images with and without the depth pre-pass differ",
            r.mesh,
            r.triangles
        );
    }
    Ok(())
}

fn measure(
    ctx: &Context,
    renderer: &mut Renderer,
    baselines: &mut BaselineRenderer,
    (style16, style64): (&Style, &Style),
    mesh_name: &str,
    level: u32,
    (w, h, frames): (u32, u32, u32),
) -> anyhow::Result<SizeReport> {
    let peak_known = reset_peak();
    let rss_before = memory_status().map(|m| m.1);
    let started = Instant::now();
    let mut scene = match mesh_name {
        "teapot" => Scene::load(&SceneSource::Teapot { level })?,
        _ => {
            let mesh = rptam::model::torus::torus(level)?;
            Scene::from_mesh(mesh, [0.9; 3])
        }
    };
    let load_mesh_ms = ms_since(started);
    let started = Instant::now();
    let world = WorldMesh::new(&scene.mesh, DMat4::IDENTITY)?;
    let load_world_ms = ms_since(started);
    // The cameras (the scene's framing finds the surface with its mesh), then the
    // scene's mesh is freed: every draw below is the camera-relative path's, as a
    // tool draws a model, from the world mesh alone.
    let camera = scene.camera(w, h, 0.0, 0.0, 0.0);
    // An orbit with a zoom: 2 degrees and 1/8 octave a frame.
    let moving: Vec<_> = (1..=frames)
        .map(|k| {
            let step = f64::from(k);
            scene.camera(w, h, step / 8.0, (2.0 * step).to_radians(), 0.0)
        })
        .collect();
    // A close orbit with a zoom, 3 octaves in (clipped, cut and culled): each
    // frame after the previous one.
    let close: Vec<_> = (0..=frames)
        .map(|k| {
            let step = f64::from(k);
            scene.camera(w, h, 3.0 + step / 8.0, (2.0 * step).to_radians(), 0.0)
        })
        .collect();
    let scene_mesh_bytes = scene.mesh.heap_bytes();
    let triangles = scene.mesh.indices.len() / 3;
    let vertices = scene.mesh.vertices.len();
    scene.mesh = Mesh::default();
    scene.positions = Vec::new();
    let settings = HatchSettings {
        base_color: scene.base_color,
        light_dir: [0.2, -1.0, 1.2],
        ambient: 0.25,
        ..HatchSettings::default()
    };
    let no_prepass = HatchSettings {
        depth_prepass: false,
        ..settings
    };
    let level_limit = settings.level_limit;
    let view = world.view_mesh(&camera, style64, level_limit);
    let gpu_before = gpu_allocated(ctx);
    let started = Instant::now();
    let gpu_view_bytes = {
        // SAFETY: the upload waits for its copy; destroyed at once, never drawn.
        let _counted = unsafe { rptam::gpu::Scoped::new(ctx, view.upload(ctx)?) };
        gpu_allocated(ctx) - gpu_before
    };
    let load_upload_ms = ms_since(started);
    let peak_rss_growth_bytes = if peak_known {
        memory_status()
            .zip(rss_before)
            .map(|((hwm, _), before)| hwm.saturating_sub(before))
    } else {
        None
    };
    let cpu_world_bytes = world.heap_bytes();
    let cpu_view_bytes = view.mesh.heap_bytes();
    let counted = cpu_world_bytes.total() as u64 + cpu_view_bytes as u64 + gpu_view_bytes;
    let view_triangles = view.mesh.indices.len() / 3;
    let view_overdraw = view.overdraw;
    drop(view);

    // Warm-up: pipelines, coverage, the view mesh's buffers.
    let (draw, drawn_camera, _) =
        renderer.prepare_world(ctx, &world, None, style64, &camera, level_limit)?;
    renderer.render(ctx, &draw, style64, &drawn_camera, &settings)?;
    renderer.render(ctx, &draw, style64, &drawn_camera, &no_prepass)?;
    baselines.render(
        ctx,
        BaselineKind::Floor,
        &draw,
        style16,
        &drawn_camera,
        &settings,
    )?;
    baselines.render(
        ctx,
        BaselineKind::Tam,
        &draw,
        style16,
        &drawn_camera,
        &settings,
    )?;
    let mut t: [Vec<f64>; 12] = Default::default();
    // Thread CPU ms of the forced build, the still, the moving and the moving
    // rebuilt view step, the close and the close rebuilt one.
    let mut cpu: [Vec<f64>; 6] = Default::default();
    let mut cpu_since = |k: usize, before: Option<u64>| {
        if let Some(ms) = super::measure::cpu_ms(before, super::measure::thread_cpu_ns()) {
            cpu[k].push(ms);
        }
    };
    let (mut builds_still, mut builds_moving, mut moves) = (0, 0, 0);
    let (mut builds_close, mut moves_close) = (0, 0);
    let mut close_counts = ViewCounts::default();
    let mut held_close = 0;
    let mut identical = true;
    let mut with_layers = 0;
    for (repeat, moved) in moving.iter().enumerate() {
        // A rebuild forced: build, then upload.
        let (started, cpu_before) = (Instant::now(), super::measure::thread_cpu_ns());
        let v = world.view_mesh(&camera, style64, level_limit);
        t[0].push(ms_since(started));
        cpu_since(0, cpu_before);
        let started = Instant::now();
        renderer.upload_view(ctx, &v, None)?;
        t[1].push(ms_since(started));
        drop(v);
        // The view step of a frame of a still camera: its first frame builds.
        renderer.prepare_world(ctx, &world, None, style64, &camera, level_limit)?;
        let before = renderer.view_builds();
        let (started, cpu_before) = (Instant::now(), super::measure::thread_cpu_ns());
        let (draw, drawn_camera, _) =
            renderer.prepare_world(ctx, &world, None, style64, &camera, level_limit)?;
        t[6].push(ms_since(started));
        cpu_since(1, cpu_before);
        builds_still += renderer.view_builds() - before;
        let floor = baselines.render(
            ctx,
            BaselineKind::Floor,
            &draw,
            style16,
            &drawn_camera,
            &settings,
        )?;
        t[2].push(floor.ms);
        let tam = baselines.render(
            ctx,
            BaselineKind::Tam,
            &draw,
            style16,
            &drawn_camera,
            &settings,
        )?;
        t[3].push(tam.ms);
        // The pre-pass forced on (without its estimate the settings decide), and off.
        let mut forced = draw;
        forced.mesh.overdraw = None;
        let with = renderer.render(ctx, &forced, style64, &drawn_camera, &settings)?;
        t[4].push(with.timings.hatch_ms);
        let without = renderer.render(ctx, &draw, style64, &drawn_camera, &no_prepass)?;
        t[5].push(without.timings.hatch_ms);
        identical &= with.depth_prepass && !without.depth_prepass && with.image == without.image;
        with_layers = with.skips.layers_shaded;
        // The view step of a frame of the orbit and zoom, a new camera after the
        // still one: as the renderer does it, and with its reuse off (built and
        // uploaded), alternating which goes first.
        for reuse in [repeat % 2 == 0, repeat % 2 == 1] {
            renderer.prepare_world(ctx, &world, None, style64, &camera, level_limit)?;
            renderer.set_view_reuse(reuse);
            let (builds, moved_before) = (renderer.view_builds(), renderer.view_moves());
            let (started, cpu_before) = (Instant::now(), super::measure::thread_cpu_ns());
            renderer.prepare_world(ctx, &world, None, style64, moved, level_limit)?;
            t[if reuse { 7 } else { 8 }].push(ms_since(started));
            cpu_since(if reuse { 2 } else { 3 }, cpu_before);
            renderer.set_view_reuse(true);
            if reuse {
                builds_moving += renderer.view_builds() - builds;
                moves += renderer.view_moves() - moved_before;
            }
        }
        // The close orbit: a close camera after the previous one, as the
        // renderer does it and with its reuse off, alternating which goes first;
        // then the C64 pass at it.
        for reuse in [repeat % 2 == 0, repeat % 2 == 1] {
            renderer.prepare_world(ctx, &world, None, style64, &close[repeat], level_limit)?;
            renderer.set_view_reuse(reuse);
            let (builds, moved_before) = (renderer.view_builds(), renderer.view_moves());
            let (started, cpu_before) = (Instant::now(), super::measure::thread_cpu_ns());
            let (draw, drawn_camera, counts) = renderer.prepare_world(
                ctx,
                &world,
                None,
                style64,
                &close[repeat + 1],
                level_limit,
            )?;
            t[if reuse { 9 } else { 10 }].push(ms_since(started));
            cpu_since(if reuse { 4 } else { 5 }, cpu_before);
            renderer.set_view_reuse(true);
            held_close = held_close.max(renderer.view_bytes());
            if reuse {
                builds_close += renderer.view_builds() - builds;
                moves_close += renderer.view_moves() - moved_before;
                close_counts = counts;
                let c64 = renderer.render(ctx, &draw, style64, &drawn_camera, &settings)?;
                t[11].push(c64.timings.hatch_ms);
            }
        }
    }
    let [view_build_ms, view_upload_ms, floor_ms, tam_ms, c64_prepass_ms, c64_no_prepass_ms, view_still_ms, view_moving_ms, view_moving_rebuilt_ms, view_close_ms, view_close_rebuilt_ms, c64_close_ms] =
        t.map(median);
    let [view_build_cpu_ms, view_still_cpu_ms, view_moving_cpu_ms, view_moving_rebuilt_cpu_ms, view_close_cpu_ms, view_close_rebuilt_cpu_ms] =
        cpu.map(|v| (!v.is_empty()).then(|| median(v)));
    Ok(SizeReport {
        mesh: mesh_name.to_string(),
        level,
        triangles,
        vertices,
        load_mesh_ms,
        load_world_ms,
        load_upload_ms,
        scene_mesh_bytes,
        cpu_world_bytes,
        cpu_view_bytes,
        gpu_view_bytes,
        counted_bytes_per_triangle: counted as f64 / triangles.max(1) as f64,
        renderer_view_bytes_close: held_close,
        held_close_bytes_per_triangle: (cpu_world_bytes.total() as u64 + held_close) as f64
            / triangles.max(1) as f64,
        peak_rss_growth_bytes,
        view_triangles,
        view_overdraw,
        prepass_pays: rptam::engine::prepass_pays(&view_overdraw, with_layers),
        view_build_ms,
        view_upload_ms,
        view_still_ms,
        view_moving_ms,
        view_moving_rebuilt_ms,
        view_build_cpu_ms,
        view_still_cpu_ms,
        view_moving_cpu_ms,
        view_moving_rebuilt_cpu_ms,
        view_builds_still: builds_still,
        view_builds_moving: builds_moving,
        view_moves_moving: moves,
        view_close_ms,
        view_close_rebuilt_ms,
        view_close_cpu_ms,
        view_close_rebuilt_cpu_ms,
        c64_close_ms,
        view_builds_close: builds_close,
        view_moves_close: moves_close,
        view_close_counts: close_counts,
        clusters: world.cluster_count(),
        floor_ms,
        tam_ms,
        c64_prepass_ms,
        c64_no_prepass_ms,
        prepass_identical: identical,
    })
}

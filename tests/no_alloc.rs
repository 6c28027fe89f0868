//! A renderer that has drawn a frame draws the next one of the same scene
//! without allocating (issue 5: "no allocation per frame"), counted by the
//! `allocation-counter` crate's global allocator for every shading mode.
//!
//! The counter is per thread, so the test makes its own thread the only
//! worker of rayon's global pool: every part of the frame then runs, and
//! is counted, on it (more threads run the same code).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use scanline::frame::Frame;
use scanline::render::{Loaded, Options, Renderer, World};
use scanline::scene::Shading;

#[test]
fn the_second_frame_allocates_nothing() {
    rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .use_current_thread()
        .build_global()
        .unwrap();
    let dir = tempfile::tempdir().unwrap();
    let obj = dir.path().join("ico.obj");
    std::fs::write(&obj, scanline::gen::icosphere_obj(4)).unwrap();
    let mut report = Vec::new();
    // The second camera is so close to the sphere that the near plane
    // cuts its nearest triangles: clipping allocates nothing either.
    let close = glam::Vec3::new(0.0, 0.0, 1.05);
    for (shading, samples, eye) in Shading::ALL
        .into_iter()
        .flat_map(|m| [(m, 1u32, None), (m, 2, None), (m, 1, Some(close))])
    {
        {
            let mut loaded = Loaded::from_path(&obj).unwrap();
            loaded.scene.width = 320;
            loaded.scene.height = 240;
            loaded.scene.shading = shading;
            loaded.scene.samples = samples;
            if let Some(eye) = eye {
                loaded.scene.camera.eye = eye;
                loaded.scene.camera.target = glam::Vec3::ZERO;
            }
            let world = World::new(&loaded, World::needs_vertex_normals(shading));
            let mut renderer = Renderer::new(0);
            let mut frame = Frame::new(0, 0);
            let options = Options::default();
            renderer.render_into(&loaded.scene, &world, &options, &mut frame);
            let first = frame.clone();
            let mut stats = None;
            let info = allocation_counter::measure(|| {
                stats = Some(renderer.render_into(&loaded.scene, &world, &options, &mut frame));
            });
            assert!(
                stats.is_some_and(|s| if eye.is_none() {
                    s.drawn > 1000
                } else {
                    s.drawn > 100 && s.clipped > 0
                }),
                "{shading:?} {eye:?}: the frame drew something (and clipped, close up): {stats:?}"
            );
            assert_eq!(frame, first, "{shading:?}: the same frame again");
            report.push((shading.name(), samples, eye.is_some(), info.count_total));
        }
    }
    assert!(
        report.iter().all(|r| r.3 == 0),
        "allocations in the second frame (mode, samples, close up, count): {report:?}"
    );
}

//! Pixel tests of the renderer on a real adapter (lavapipe in CI). Without an adapter they print
//! a SKIP notice and pass, unless `ISOBLOB_REQUIRE_ADAPTER=1`, when they fail.
//!
//! Each rendered object is checked against its own implicit surface: the pixels drawn as the
//! object must cover its reference area (a fine grid quadrature of `F >= Iso` with the Wyvill
//! kernel) within 3%, the background flooded from the box's corner must not get inside the
//! surface (the outline is closed), and no background pixel may lie inside it.

use std::io::Write;

use glam::DVec2;
use image::RgbaImage;
use isoblob_render::palette::{self, Rgb};
use isoblob_render::{Letterbox, Offscreen, Overlays, RenderError, View};
use isoblob_sim::kernel::wyvill;
use isoblob_sim::{Frame, Material, PrimitiveSpec, Scene, World, WorldOptions, ISO};

/// The offscreen renderer, or `None` (after a SKIP notice) when no adapter is found and none is
/// required.
fn offscreen(test: &str) -> Option<Offscreen> {
    offscreen_with(test, isoblob_render::SAMPLES)
}

fn offscreen_with(test: &str, samples: u32) -> Option<Offscreen> {
    match Offscreen::with_samples(samples) {
        Ok(o) => {
            let i = o.adapter_info();
            eprintln!("{test}: rendering on {} ({:?}, {:?})", i.name, i.backend, i.device_type);
            Some(o)
        }
        Err(e) if std::env::var("ISOBLOB_REQUIRE_ADAPTER").as_deref() == Ok("1") => {
            panic!("{test}: ISOBLOB_REQUIRE_ADAPTER=1 but {e}")
        }
        Err(e) => {
            // Straight to the stderr handle, which the test harness does not capture, so the
            // notice shows even when the test passes.
            let _ = writeln!(std::io::stderr(), "SKIP {test}: {e} (set ISOBLOB_REQUIRE_ADAPTER=1 to make this a failure)");
            None
        }
    }
}

/// Saves `img` as `NAME.png` in the folder `ISOBLOB_RENDER_DUMP` names, when it is set.
fn dump(name: &str, img: &RgbaImage) {
    if let Some(dir) = std::env::var_os("ISOBLOB_RENDER_DUMP") {
        let path = std::path::Path::new(&dir).join(format!("{name}.png"));
        img.save(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    }
}

fn world(scene: &Scene, steps: usize) -> World {
    let mut w = World::new(scene, WorldOptions::default()).expect("scene builds");
    for _ in 0..steps {
        w.step();
    }
    w
}

fn lin(c: Rgb) -> [f32; 3] {
    c.map(palette::srgb_to_linear)
}

fn dist(a: [f32; 3], b: [f32; 3]) -> f32 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// The blended field of one object (bodies and bulges) at `p`.
fn field(frame: &Frame, object: u32, p: DVec2) -> f64 {
    let pr = frame.primitives;
    (0..pr.len())
        .filter(|&i| pr.object[i] == object)
        .map(|i| pr.strength[i] * wyvill((p - pr.pos[i]).length_squared() / (pr.radius[i] * pr.radius[i])))
        .sum()
}

/// Area of `{F >= Iso}` inside the box by quadrature on 0.25-unit cells over the object's
/// bounding box.
fn reference_area(frame: &Frame, object: u32) -> f64 {
    let pr = frame.primitives;
    let (mut lo, mut hi) = (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY));
    for i in (0..pr.len()).filter(|&i| pr.object[i] == object) {
        lo = lo.min(pr.pos[i] - DVec2::splat(pr.radius[i]));
        hi = hi.max(pr.pos[i] + DVec2::splat(pr.radius[i]));
    }
    lo = lo.max(DVec2::ZERO);
    hi = hi.min(frame.size);
    let h = 0.25;
    let (nx, ny) = (((hi.x - lo.x) / h).ceil() as usize, ((hi.y - lo.y) / h).ceil() as usize);
    let mut inside = 0usize;
    for j in 0..ny {
        for i in 0..nx {
            let p = lo + DVec2::new((i as f64 + 0.5) * h, (j as f64 + 0.5) * h);
            if p.x < frame.size.x && p.y < frame.size.y && field(frame, object, p) >= ISO {
                inside += 1;
            }
        }
    }
    inside as f64 * h * h
}

/// What the pixels of one image say about one object.
struct Check {
    /// Box pixels drawn as the object (colour at least half way from the background to the
    /// outline colour), in world area units.
    drawn_area: f64,
    reference_area: f64,
    /// Background pixels reached by a flood fill from the box's corner, deep inside the surface.
    flooded_inside: usize,
    /// Background pixels anywhere deep inside the surface.
    background_inside: usize,
    /// Object pixels well outside the surface.
    drawn_outside: usize,
}

/// `F` differs from `Iso` by this much about 2.5 units (2.5 px at scale 1) from a lone R = 80
/// primitive's surface (`|grad F| = 0.0198` there).
const FIELD_MARGIN: f64 = 0.05;

fn check(img: &RgbaImage, frame: &Frame, lb: &Letterbox, object: u32) -> Check {
    let info = frame.object(object).expect("object exists");
    let base = frame.materials[info.material as usize].color;
    let fill = lin(palette::object_shade(base, object));
    let outline = lin(palette::outline_of(palette::object_shade(base, object)));
    let bg = lin(palette::BACKGROUND);
    let threshold = 0.5 * dist(outline, bg);
    assert!(dist(fill, bg) > threshold, "fill and background must be told apart");

    let (w, h) = img.dimensions();
    let mut is_object = vec![false; (w * h) as usize];
    let mut in_box = vec![false; (w * h) as usize];
    let mut f = vec![0.0f64; (w * h) as usize];
    for y in 0..h {
        for x in 0..w {
            let k = (y * w + x) as usize;
            let p = lb.to_world(DVec2::new(x as f64 + 0.5, y as f64 + 0.5));
            in_box[k] = p.x > 0.0 && p.y > 0.0 && p.x < frame.size.x && p.y < frame.size.y;
            let px = img.get_pixel(x, y).0;
            let c = [px[0], px[1], px[2]].map(|v| palette::srgb_to_linear(v as f32 / 255.0));
            is_object[k] = dist(c, bg) >= threshold;
            f[k] = field(frame, object, p);
        }
    }
    let drawn = (0..is_object.len()).filter(|&k| in_box[k] && is_object[k]).count();
    // Flood the background (4-connected) from the box's top-left pixel.
    let start = lb.to_px(DVec2::new(1.0, frame.size.y - 1.0));
    let s = start.y as u32 * w + start.x as u32;
    assert!(!is_object[s as usize], "the box's corner must be background");
    let mut reached = vec![false; is_object.len()];
    let mut stack = vec![s];
    reached[s as usize] = true;
    while let Some(k) = stack.pop() {
        let (x, y) = (k % w, k / w);
        let mut visit = |n: u32| {
            let n_ = n as usize;
            if in_box[n_] && !is_object[n_] && !reached[n_] {
                reached[n_] = true;
                stack.push(n);
            }
        };
        if x > 0 {
            visit(k - 1);
        }
        if x + 1 < w {
            visit(k + 1);
        }
        if y > 0 {
            visit(k - w);
        }
        if y + 1 < h {
            visit(k + w);
        }
    }
    let deep = |k: usize| in_box[k] && f[k] >= ISO + FIELD_MARGIN;
    Check {
        drawn_area: drawn as f64 / (lb.scale * lb.scale),
        reference_area: reference_area(frame, object),
        flooded_inside: (0..f.len()).filter(|&k| reached[k] && deep(k)).count(),
        background_inside: (0..f.len()).filter(|&k| !is_object[k] && deep(k)).count(),
        drawn_outside: (0..f.len()).filter(|&k| in_box[k] && is_object[k] && f[k] <= ISO - FIELD_MARGIN).count(),
    }
}

fn assert_object_drawn(name: &str, c: &Check) {
    let rel = (c.drawn_area - c.reference_area).abs() / c.reference_area;
    eprintln!(
        "{name}: drawn area {:.1}, reference {:.1} ({:+.2}%), flooded inside {}, background inside {}, drawn outside {}",
        c.drawn_area,
        c.reference_area,
        100.0 * (c.drawn_area / c.reference_area - 1.0),
        c.flooded_inside,
        c.background_inside,
        c.drawn_outside
    );
    assert!(rel < 0.03, "{name}: drawn area {} vs reference {} ({:.2}%)", c.drawn_area, c.reference_area, 100.0 * rel);
    assert_eq!(c.flooded_inside, 0, "{name}: the outline is not closed: the background floods inside the surface");
    assert_eq!(c.background_inside, 0, "{name}: background pixels inside the surface");
    assert_eq!(c.drawn_outside, 0, "{name}: object pixels well outside the surface");
}

#[test]
fn drop_blob_resting_on_the_floor_is_drawn_as_its_surface() {
    let Some(mut off) = offscreen("drop_blob") else { return };
    let scene = isoblob_sim::embedded::resolve("drop-blob").unwrap();
    let w = world(&scene, 240);
    let frame = w.frame();
    assert_eq!(frame.objects.len(), 1);
    let view = View::new([712, 712]);
    let lb = view.letterbox(frame.size);
    assert!((lb.scale - 1.0).abs() < 1e-12, "712 px with a 6 px margin is 1 px per unit");
    let (img, stats) = off.render(&frame, &view).unwrap();
    dump("drop-blob", &img);
    assert_eq!(stats.failures, 0);
    let id = frame.objects[0].id;
    let c = check(&img, &frame, &lb, id);
    assert_object_drawn("drop-blob", &c);
    // y is up: the blob resting on the floor is drawn in the bottom rows of the image.
    let centre = frame.objects[0].centre;
    assert!(centre.y < 60.0, "the blob rests on the floor: {centre}");
    let px = lb.to_px(centre);
    assert!(px.y > 650.0 && px.y < 706.0, "{px}");
    let p = img.get_pixel(px.x as u32, px.y as u32).0;
    let fill = palette::object_shade(frame.materials[0].color, id).map(|v| (v * 255.0).round() as i32);
    for ch in 0..3 {
        assert!((p[ch] as i32 - fill[ch]).abs() <= 2, "centre pixel {p:?} is the fill {fill:?}");
    }
}

fn blended_pair_scene() -> Scene {
    Scene {
        name: "blended-pair".into(),
        gravity: (0.0, 0.0),
        materials: vec![Material::default_water()],
        primitives: vec![PrimitiveSpec::at(320.0, 350.0), PrimitiveSpec::at(380.0, 350.0)],
        ..Scene::default()
    }
}

fn blended_pair(samples: u32) {
    let name = format!("blended pair, {samples}x MSAA");
    let Some(mut off) = offscreen_with(&name, samples) else { return };
    assert_eq!(off.renderer().samples(), samples);
    let w = world(&blended_pair_scene(), 5);
    let frame = w.frame();
    assert_eq!(frame.objects.len(), 1, "two primitives 60 apart blend into one object");
    // A wide target: the world is letterboxed, scale 788 / 700.
    let view = View::new([1000, 800]);
    let lb = view.letterbox(frame.size);
    let (img, stats) = off.render(&frame, &view).unwrap();
    dump(&format!("blended-pair-{samples}x"), &img);
    assert_eq!(stats.failures, 0);
    let c = check(&img, &frame, &lb, frame.objects[0].id);
    assert_object_drawn(&name, &c);
    // The bars left and right of the box are the letterbox colour.
    let bar = palette::LETTERBOX.map(|v| (v * 255.0).round() as i32);
    let p = img.get_pixel(5, 400).0;
    assert!((0..3).all(|ch| (p[ch] as i32 - bar[ch]).abs() <= 2), "{p:?}");
}

#[test]
fn blended_pair_is_drawn_as_one_surface() {
    blended_pair(4);
}

#[test]
fn blended_pair_single_sample_is_drawn_as_one_surface() {
    blended_pair(1);
}

#[test]
fn buffers_are_reused_between_frames() {
    let Some(mut off) = offscreen("buffers_reused") else { return };
    let scene = isoblob_sim::embedded::resolve("funnel-36-high").unwrap();
    let mut w = world(&scene, 200);
    for (overlays, label) in [(Overlays::default(), "default overlays"), (Overlays::parse("all").unwrap(), "all overlays")] {
        let view = View { overlays, ..View::new([1400, 900]) };
        off.render(&w.frame(), &view).unwrap();
        let after_first = off.renderer().allocations();
        let (mut cpu, mut wall) = (Vec::new(), Vec::new());
        for _ in 0..10 {
            w.step();
            let t = std::time::Instant::now();
            let (_, stats) = off.render(&w.frame(), &view).unwrap();
            wall.push(t.elapsed().as_secs_f64() * 1e3);
            cpu.push(stats.cpu_ms);
        }
        assert_eq!(off.renderer().allocations(), after_first, "{label}: no buffer was recreated");
        cpu.sort_by(f64::total_cmp);
        wall.sort_by(f64::total_cmp);
        eprintln!(
            "funnel-36-high 1400x900, {label}: prepare (CPU geometry + uploads) median {:.3} ms, max {:.3} ms; whole offscreen frame with read-back median {:.1} ms",
            cpu[5], cpu[9], wall[5]
        );
    }
}

#[test]
fn overlays_show_seeds_and_the_field() {
    let Some(mut off) = offscreen("overlays") else { return };
    let scene = isoblob_sim::embedded::resolve("drop-blob").unwrap();
    // Step until the blob presses on the floor, so that a few seeds are squashed (the first
    // touch may squash a single seed, drawn under its neighbours' polygon edges).
    let mut w = world(&scene, 60);
    while w.frame().metrics.squashed_seeds < 3 {
        assert!(w.step_count() < 600, "the blob never touches the floor");
        w.step();
    }
    let frame = w.frame();
    let view = View { overlays: Overlays::parse("seeds,heat").unwrap(), ..View::new([712, 712]) };
    let lb = view.letterbox(frame.size);
    let (img, _) = off.render(&frame, &view).unwrap();
    dump("overlays", &img);
    let near = |c: Rgb, p: [u8; 4]| (0..3).all(|ch| (p[ch] as f32 - c[ch] * 255.0).abs() <= 3.0);
    assert!(img.pixels().any(|p| near(palette::SEED_SQUASHED, p.0)), "squashed seeds on the floor are drawn");
    assert!(img.pixels().any(|p| near(palette::SEED_VALID, p.0)), "valid seeds are drawn");
    // Just outside the surface the heat map tints the background.
    let o = frame.objects[0].centre;
    let p = img.get_pixel(lb.to_px(o).x as u32, lb.to_px(DVec2::new(o.x, 95.0)).y as u32).0;
    assert!(!near(palette::BACKGROUND, p), "field shown above the blob: {p:?}");
}

#[test]
fn bad_sizes_are_errors() {
    let Some(mut off) = offscreen("bad_sizes") else { return };
    let scene = isoblob_sim::embedded::resolve("drop-blob").unwrap();
    let w = world(&scene, 0);
    let max = off.max_side();
    for size in [[0, 10], [10, 0], [max + 1, 10]] {
        match off.render(&w.frame(), &View::new(size)) {
            Err(RenderError::Size { .. }) => {}
            other => panic!("{size:?}: {:?}", other.map(|_| ())),
        }
    }
}

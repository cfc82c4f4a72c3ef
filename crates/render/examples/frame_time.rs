//! Times the renderer on the offscreen device: `cargo run --release -p isoblob-render --example
//! frame_time -- [SCENE] [WxH] [OVERLAYS] [SAMPLES]` (defaults funnel-36-high 1400x900 none 4). Prints the
//! CPU side (`prepare`: geometry and uploads) and the GPU side (`render`, submitted and waited
//! for, no read-back) per frame, median over 60 frames of a running simulation.

use std::time::Instant;

use isoblob_render::{Overlays, Renderer, View, OFFSCREEN_FORMAT};
use isoblob_sim::{World, WorldOptions};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let scene = args.first().map_or("funnel-36-high", String::as_str);
    let (w, h) = args.get(1).and_then(|s| s.split_once('x')).map_or(Ok((1400, 900)), |(a, b)| Ok::<_, std::num::ParseIntError>((a.parse()?, b.parse()?)))?;
    let overlays = Overlays::parse(args.get(2).map_or("none", String::as_str))?;
    let samples: u32 = args.get(3).map_or(Ok(4), |s| s.parse())?;

    let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
    let adapter = pollster::block_on(instance.request_adapter(&Default::default()))?;
    let (device, queue) = pollster::block_on(adapter.request_device(&Default::default()))?;
    let target = device.create_texture(&wgpu::TextureDescriptor {
        label: None,
        size: wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: OFFSCREEN_FORMAT,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
        view_formats: &[],
    });
    let target = target.create_view(&Default::default());
    let mut renderer = Renderer::with_samples(&device, OFFSCREEN_FORMAT, samples);
    let mut world = World::new(&isoblob_sim::embedded::resolve(scene)?, WorldOptions::default())?;
    for _ in 0..200 {
        world.step();
    }
    let view = View { overlays, ..View::new([w, h]) };
    let (mut cpu, mut gpu) = (Vec::new(), Vec::new());
    for frame in 0..70 {
        world.step();
        let stats = renderer.prepare(&device, &queue, &world.frame(), &view);
        let t = Instant::now();
        let mut encoder = device.create_command_encoder(&Default::default());
        renderer.render(&mut encoder, &target);
        queue.submit([encoder.finish()]);
        device.poll(wgpu::PollType::wait_indefinitely())?;
        if frame >= 10 {
            cpu.push(stats.cpu_ms);
            gpu.push(t.elapsed().as_secs_f64() * 1e3);
        }
    }
    cpu.sort_by(f64::total_cmp);
    gpu.sort_by(f64::total_cmp);
    let info = adapter.get_info();
    println!(
        "{scene} {w}x{h} overlays {:?}, {samples}x MSAA, on {} ({:?}): prepare median {:.3} ms (max {:.3}), render median {:.2} ms (max {:.2})",
        args.get(2).map_or("none", String::as_str),
        info.name,
        info.backend,
        cpu[cpu.len() / 2],
        cpu[cpu.len() - 1],
        gpu[gpu.len() / 2],
        gpu[gpu.len() - 1]
    );
    Ok(())
}

//! `isoblob shot SCENE --out FILE.png`: steps a scene headless and renders its last frame with
//! the app's renderer into an offscreen texture, written as a PNG.

use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use clap::Args;
use isoblob_render::{Offscreen, Overlays, View};
use isoblob_sim::scene::VolumeMode;
use isoblob_sim::{World, WorldOptions};

/// Largest image side `--size` accepts.
pub const MAX_SIDE: u32 = 8192;

#[derive(Args)]
pub struct ShotArgs {
    /// An embedded scene name (see `isoblob scenes`) or a path to a .ron scene file.
    pub scene: String,
    /// Steps (frames of the scene's dt) to run before the picture is taken.
    #[arg(long, default_value_t = 120)]
    pub steps: u64,
    /// Image size in pixels, WIDTHxHEIGHT (each side 1..=8192); the world is letterboxed into it.
    #[arg(long, default_value = "900x900", value_name = "WxH")]
    pub size: String,
    /// Seeds per primitive (8..=720), overriding the scene's.
    #[arg(long)]
    pub seeds: Option<u32>,
    /// Volume preservation mode (off, paper, controlled), overriding the scene's.
    #[arg(long, value_name = "MODE")]
    pub volume: Option<String>,
    /// Overlays, comma-separated: seeds, axes, bulges, graph, heat (or all, none).
    #[arg(long, default_value = "none", value_name = "LIST")]
    pub overlays: String,
    /// The PNG file to write.
    #[arg(long, value_name = "FILE.png")]
    pub out: PathBuf,
}

/// Parses `WIDTHxHEIGHT`, each side in `1..=MAX_SIDE`.
pub fn parse_size(s: &str) -> Result<[u32; 2]> {
    let Some((w, h)) = s.trim().split_once(['x', 'X']) else {
        bail!("--size `{s}`: expected WIDTHxHEIGHT in pixels, such as 900x900");
    };
    let side = |v: &str, what: &str| -> Result<u32> {
        let n: u32 = v.trim().parse().with_context(|| format!("--size `{s}`: the {what} `{v}` is not a whole number of pixels"))?;
        if n == 0 || n > MAX_SIDE {
            bail!("--size `{s}`: the {what} must be 1..={MAX_SIDE} pixels, not {n}");
        }
        Ok(n)
    };
    Ok([side(w, "width")?, side(h, "height")?])
}

pub fn shot(args: &ShotArgs) -> Result<()> {
    let size = parse_size(&args.size)?;
    let overlays = Overlays::parse(&args.overlays).map_err(|e| anyhow::anyhow!("--overlays: {e}"))?;
    let volume = match args.volume.as_deref() {
        None => None,
        Some(v) => Some(VolumeMode::parse(v).with_context(|| {
            let names: Vec<&str> = VolumeMode::ALL.iter().map(|m| m.name()).collect();
            format!("--volume `{v}`: expected one of {}", names.join(", "))
        })?),
    };
    let scene = isoblob_sim::embedded::resolve(&args.scene)?;
    let mut world = World::new(&scene, WorldOptions { seeds: args.seeds, ..Default::default() })?;
    if let Some(mode) = volume {
        world.set_volume_mode(mode);
    }
    for _ in 0..args.steps {
        world.step();
    }
    let mut off = Offscreen::new()?;
    if overlays.heat && !off.renderer().heat_supported() {
        eprintln!("isoblob shot: this adapter cannot run the heat map; drawing without it");
    }
    let frame = world.frame();
    let (img, stats) = off.render(&frame, &View { size_px: size, area: None, overlays })?;
    img.save_with_format(&args.out, image::ImageFormat::Png)
        .with_context(|| format!("{}: cannot write the PNG", args.out.display()))?;
    let info = off.adapter_info();
    println!(
        "wrote {} ({}x{}, step {}, volume {}, {} objects, {} primitives ({} bulges), {} triangles, adapter {} on {:?})",
        args.out.display(),
        size[0],
        size[1],
        frame.step,
        world.volume_mode().name(),
        frame.objects.len(),
        frame.primitives.len(),
        frame.primitives.len() - frame.bodies,
        stats.indices / 3,
        info.name,
        info.backend
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_parse_or_say_why_not() {
        assert_eq!(parse_size("1400x900").unwrap(), [1400, 900]);
        assert_eq!(parse_size("7X5").unwrap(), [7, 5]);
        for (bad, says) in [("0x0", "1..=8192"), ("abc", "WIDTHxHEIGHT"), ("8193x10", "1..=8192"), ("10xfoo", "not a whole number"), ("-3x4", "not a whole number")] {
            let e = format!("{:#}", parse_size(bad).unwrap_err());
            assert!(e.contains(says), "{bad}: {e}");
        }
    }
}

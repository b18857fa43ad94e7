//! The `ashlar` command line: thin; it parses, calls the library, prints.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use anyhow::{Context as _, Result};
use ashlar::demo::{Cube, CubeOptions, TexturedQuad, Triangle};
use ashlar::gpu::{list_devices, ColorFormat, ContextOptions};
use ashlar::render::passes::wireframe::Wireframe;
use ashlar::render::{DisplacementPath, Pass, RenderOptions, Renderer, SceneRenderer, TargetDesc};
use ashlar::scene::Scene;
use ashlar::Context;
use ashlar_harness::report::write_report;
use ashlar_harness::run::{run_suite, RunOptions, Status};
use ashlar_harness::shard::Shard;
use ashlar_harness::suite::Suite;
use ashlar_harness::sweep;
use ashlar_harness::sweep_partial;
use clap::{Parser, Subcommand, ValueEnum};

#[derive(Parser)]
#[command(name = "ashlar", version, about = "A headless Vulkan renderer")]
struct Cli {
    /// Turn on the Vulkan validation layer (also ASHLAR_VALIDATION=1).
    #[arg(long, global = true)]
    validation: bool,
    /// The most device memory the renderer's buffers and images may hold, like 512M or 2G
    /// (also ASHLAR_DEVICE_MEMORY_LIMIT); beyond it a scene fails as on a full device (exit 3).
    #[arg(long, global = true, value_name = "SIZE", value_parser = parse_size)]
    memory_limit: Option<u64>,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// List Vulkan devices, their API versions and the limits that matter to Ashlar.
    Info,
    /// Render every scene of a suite file, compare each with its golden (FLIP, PSNR, SSIM,
    /// max difference), write a report folder (HTML, JSON, JUnit XML); exit 1 on any failure.
    Harness {
        suite: PathBuf,
        /// The report folder.
        #[arg(short, long, default_value = "out/harness")]
        out: PathBuf,
        /// Write missing goldens (look at them before committing them).
        #[arg(long)]
        bless: bool,
        /// Also rasterize each scene's flat and unlit parts on the CPU (`ashlar::reference`)
        /// and compare coverage and depth with the device pixel for pixel.
        #[arg(long)]
        reference_raster: bool,
        /// Run shard I of N (from 0): this process's share of the scenes, balanced by cost,
        /// written as OUT/shards/part-I-of-N.json for `ashlar merge`. Without it the index
        /// comes from JOB_COMPLETION_INDEX (Kubernetes), SLURM_ARRAY_TASK_ID (Slurm) or
        /// ASHLAR_SHARD_INDEX, when one is set.
        #[arg(long, value_name = "I/N")]
        shard: Option<String>,
        /// The shard count where the scheduler does not say it (a Kubernetes Indexed Job's
        /// completions).
        #[arg(long, value_name = "N")]
        shards: Option<usize>,
    },
    /// Join the partial reports of a sharded harness run (every DIR/shards/part-*.json) into
    /// the report an unsharded run writes (exit codes as the harness's); likewise a sharded
    /// sweep's (sweep-part-*) and a sharded `render --frames`'s records (frames-part-*, joined
    /// into frames.json, the frames copied into --out where they are elsewhere).
    Merge {
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// The report folder (default: the first DIR).
        #[arg(short, long)]
        out: Option<PathBuf>,
    },
    /// Render one scene over a grid of quality settings, compare each with a reference, and
    /// print error against median time; writes table.md, sweep.csv, sweep.png and sweep.svg.
    Sweep {
        scene: PathBuf,
        /// An axis of the grid, `key=v1,v2,..` (msaa, supersampling, mip, anisotropy, tessellation, spp, depth, width, height,
        /// format, integrator, patch_area); repeat for more axes.
        #[arg(long = "grid", required = true)]
        grid: Vec<String>,
        /// The reference: the scene rendered with `key=value` (repeatable), e.g.
        /// `--reference supersampling=8`.
        #[arg(long, conflicts_with = "reference_image")]
        reference: Vec<String>,
        /// Or a reference image file.
        #[arg(long)]
        reference_image: Option<PathBuf>,
        /// Timed renders per setting (after one warm-up); the median is reported. 0: the
        /// one frame's own time (for slow settings).
        #[arg(long, default_value_t = 5)]
        repeats: usize,
        /// A setting for every render, reference included, `key=value` (repeatable), e.g.
        /// `--set width=64 --set format=hdr`.
        #[arg(long = "set")]
        set: Vec<String>,
        #[arg(short, long, default_value = "out/sweep")]
        out: PathBuf,
        /// Run shard I of N of the grid's points (balanced by cost; each shard renders the
        /// reference too), written as OUT/shards/sweep-part-I-of-N.json for `ashlar merge`;
        /// or from the scheduler's environment, as for `harness`.
        #[arg(long, value_name = "I/N")]
        shard: Option<String>,
        #[arg(long, value_name = "N")]
        shards: Option<usize>,
    },
    /// Render a scene file (.toml or .json), or a built-in demo, to an image file
    /// (.png, .exr or .hdr).
    Render {
        /// The scene file; without it, the demo named by --demo is rendered.
        scene: Option<PathBuf>,
        /// Print what was built (pipelines, passes, resources) and the time of each phase.
        #[arg(long)]
        stats: bool,
        /// Where displacement maps and bicubic patches are tessellated: in tessellation shaders
        /// where the device has them (auto), or on the CPU at load (cpu).
        #[arg(long, value_enum, default_value_t = Displacement::Auto)]
        displacement: Displacement,
        /// Frustum culling only, even in a scene with cells and portals (render.portal_culling = false).
        #[arg(long)]
        no_portals: bool,
        /// Draw every opaque triangle's edges over the picture, in this colour (linear RGB,
        /// `r,g,b`; black without a value): polygon-mode lines where the device has
        /// fillModeNonSolid, else a barycentric-edge shader.
        #[arg(long, value_name = "R,G,B", num_args = 0..=1, default_missing_value = "0,0,0")]
        wireframe: Option<String>,
        /// Render N frames on an orbit about the camera's target (around its up axis, --orbit
        /// degrees in all), into the numbered files -o names (frame-####.png), with a record
        /// of them (frames.json) that a retry uses to skip finished frames.
        #[arg(long, value_name = "N")]
        frames: Option<usize>,
        /// The orbit's angle in degrees, with --frames (360 by default).
        #[arg(long, value_name = "DEGREES", requires = "frames", conflicts_with = "cameras")]
        orbit: Option<f64>,
        /// Render a frame per camera of this file (.toml or .json: [[cameras]], each with an
        /// optional name and the keys of a scene's [camera]), as --frames does; with
        /// --frames N, N frames along a Catmull-Rom path through the cameras.
        #[arg(long, value_name = "FILE")]
        cameras: Option<PathBuf>,
        /// With --frames or --cameras: render shard I of N of the frames, its record in
        /// FOLDER/shards/frames-part-I-of-N.json for `ashlar merge`; or from the scheduler's
        /// environment, as for `harness`.
        #[arg(long, value_name = "I/N")]
        shard: Option<String>,
        #[arg(long, value_name = "N")]
        shards: Option<usize>,
        #[arg(long, value_enum, default_value_t = Demo::Cube)]
        demo: Demo,
        #[arg(short, long, default_value = "out/cube.png")]
        output: PathBuf,
        #[arg(long, default_value_t = 800)]
        width: u32,
        #[arg(long, default_value_t = 600)]
        height: u32,
        /// MSAA samples per pixel (1, or what the device offers: 4 on lavapipe).
        #[arg(long, default_value_t = 4)]
        msaa: u32,
        /// Target format: rgba8 (sRGB), rgba16f or rgba32f (float, for .exr/.hdr).
        #[arg(long, default_value = "rgba8")]
        format: String,
        /// Cube rotation about y, in degrees.
        #[arg(long, default_value_t = 35.0)]
        yaw: f32,
        /// Cube rotation about x, in degrees.
        #[arg(long, default_value_t = 25.0)]
        pitch: f32,
    },
}

#[derive(Clone, Copy, ValueEnum)]
enum Displacement {
    Auto,
    Cpu,
}

#[derive(Clone, Copy, ValueEnum)]
enum Demo {
    Triangle,
    Cube,
    Textured,
}

fn main() -> ExitCode {
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("warn")).init();
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("ashlar: error: {e:#}");
            ExitCode::from(exit_code(&e))
        }
    }
}

fn parse_size(text: &str) -> std::result::Result<u64, String> {
    ashlar::gpu::parse_bytes(text)
}

fn run(cli: Cli) -> Result<()> {
    let options = |validation: bool| {
        let defaults = ContextOptions::default();
        let on = defaults.validation || validation;
        ContextOptions { memory_limit: cli.memory_limit, ..defaults.with_validation(on) }
    };
    match cli.command {
        Command::Info => info(),
        Command::Harness { suite, out, bless, reference_raster, shard, shards } => {
            check_output_dir(&out)?;
            let shard = which_shard(shard.as_deref(), shards)?;
            let suite = Suite::load(&suite)?;
            let ctx = Context::new(&options(cli.validation))?;
            let report = run_suite(&ctx, &suite, &out, RunOptions { bless, progress: true, reference_raster, shard })?;
            for r in report.results.iter().filter(|r| r.status == Status::Blessed) {
                println!("blessed {} (look at it before committing it)", r.golden.display());
            }
            match shard {
                Some(s) => {
                    let junit = ashlar_harness::partial::write_junit(&out, s, &report)?;
                    println!(
                        "ashlar harness: shard {s}: {} passed, {} failed; partial report: {}, {} (join the shards with `ashlar merge`)",
                        report.passed,
                        report.failed,
                        ashlar_harness::partial::part_path(&out, s).display(),
                        junit.display()
                    )
                }
                None => {
                    let files = write_report(&report, &out)?;
                    println!("ashlar harness: {} passed, {} failed; report: {}", report.passed, report.failed, files[0].display());
                }
            }
            check_validation(&ctx)?;
            exit_with(report.exit_code(), format!("{} of {} scenes failed", report.failed, report.results.len()))
        }
        Command::Merge { dirs, out } => {
            let out = out.unwrap_or_else(|| dirs[0].clone());
            check_output_dir(&out)?;
            if ashlar_harness::frames::present(&dirs[0]) {
                let doc = ashlar_harness::frames::merge(&dirs, &out)?;
                println!(
                    "ashlar merge: {} frames of {}; record: {}",
                    doc.frames.len(),
                    doc.scene.display(),
                    out.join("frames.json").display()
                );
                return Ok(());
            }
            if sweep_partial::present(&dirs[0]) {
                let (points, scene, devices) = sweep_partial::merge(&dirs)?;
                return write_sweep(&points, &format!("{}: error against time on {devices}", scene.display()), &out);
            }
            let report = ashlar_harness::partial::merge(&dirs, &out)?;
            let files = write_report(&report, &out)?;
            println!("ashlar merge: {} passed, {} failed; report: {}", report.passed, report.failed, files[0].display());
            exit_with(report.exit_code(), format!("{} of {} scenes failed", report.failed, report.results.len()))
        }
        Command::Sweep { scene, grid, reference, reference_image, repeats, set, out, shard, shards } => {
            check_output_dir(&out)?;
            let shard = which_shard(shard.as_deref(), shards)?;
            let mut desc = ashlar::scene::load::read_scene_file(&scene)?;
            for s in &set {
                let (k, v) = sweep::parse_axis(s)?;
                sweep::apply(&mut desc, &k, &v.join(","))?;
            }
            let base = scene.parent().map(|p| p.to_path_buf()).unwrap_or_default();
            let grid = grid.iter().map(|g| sweep::parse_axis(g)).collect::<ashlar::Result<Vec<_>>>()?;
            let reference = match reference_image {
                Some(p) if !p.is_file() => anyhow::bail!("reference image {}: not a file", p.display()),
                Some(p) => sweep::Reference::Image(p),
                None if reference.is_empty() => anyhow::bail!("give --reference key=value or --reference-image FILE"),
                None => sweep::Reference::Settings(
                    reference.iter().map(|r| sweep::parse_axis(r).map(|(k, v)| (k, v.join(",")))).collect::<ashlar::Result<Vec<_>>>()?,
                ),
            };
            let ctx = Context::new(&options(cli.validation))?;
            if let Some(sh) = shard {
                let run = sweep_partial::run_shard(&ctx, &desc, &base, &scene, &grid, &reference, repeats, sh, &out)?;
                println!(
                    "ashlar sweep: shard {sh}: {} of {} points ({} measured, {} already there); partial: {} (join the shards with `ashlar merge`)",
                    run.part.points.len(),
                    run.part.points_total,
                    run.measured,
                    run.kept,
                    run.path.display()
                );
                return check_validation(&ctx);
            }
            let points = sweep::run_sweep(&ctx, &desc, &base, &grid, &reference, repeats)?;
            write_sweep(&points, &format!("{}: error against time on {}", scene.display(), ctx.info().name), &out)?;
            check_validation(&ctx)
        }
        Command::Render {
            scene: Some(path),
            stats,
            output,
            displacement,
            no_portals,
            wireframe,
            frames,
            orbit,
            cameras,
            shard,
            shards,
            ..
        } => {
            let displacement = match displacement {
                Displacement::Auto => DisplacementPath::Auto,
                Displacement::Cpu => DisplacementPath::Cpu,
            };
            let wireframe = wireframe.map(|c| parse_color(&c)).transpose()?.map(|color| Wireframe { color, ..Wireframe::default() });
            let render_options = RenderOptions { displacement, wireframe };
            let source = match (cameras, frames) {
                (Some(file), frames) => Some(FrameSource::Cameras { file, frames }),
                (None, Some(frames)) => Some(FrameSource::Orbit { frames, degrees: orbit.unwrap_or(360.0) }),
                (None, None) => None,
            };
            if let Some(source) = source {
                let many = Many { scene: path, output, source, shard: which_shard(shard.as_deref(), shards)?, no_portals };
                return render_many(many, render_options, options(cli.validation));
            }
            if shard.is_some() || shards.is_some() {
                anyhow::bail!("--shard and --shards split the frames of --frames or --cameras; one frame is not split");
            }
            // Everything that can be checked is checked before any GPU work starts.
            ashlar::output::check_output_path(&output, true)?;
            let t0 = Instant::now();
            let mut scene = Scene::load(&path)?;
            scene.render.portal_culling &= !no_portals;
            let ctx = Context::new(&options(cli.validation))?;
            let mut renderer = SceneRenderer::with_options(&ctx, &scene, &render_options)?;
            // Ray-traced frames report each tile: a bar on a terminal with the samples per pixel
            // traced and the time left (each adaptive round is a pass of its own).
            let bar = std::io::stderr().is_terminal().then(|| {
                let b = indicatif::ProgressBar::new(0);
                b.set_style(
                    indicatif::ProgressStyle::with_template("{bar:30} {msg}, {elapsed} (about {eta} left)")
                        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
                );
                b
            });
            if let Some(b) = bar.clone() {
                let pixels = (scene.output.width as f64 * scene.output.height as f64).max(1.0);
                renderer.set_progress(Some(Box::new(move |done, all| {
                    if all > 0 {
                        b.set_length(all);
                        b.set_position(done);
                        b.set_message(format!("{:.1}/{:.1} samples per pixel", done as f64 / pixels, all as f64 / pixels));
                    }
                })));
            }
            let pixels = renderer.render(&scene);
            if let Some(b) = &bar {
                b.finish_and_clear();
            }
            let pixels = pixels?;
            create_parent(&output)?;
            pixels.save(&output)?;
            println!(
                "ashlar: wrote {} from {} on {} in {:.1} ms",
                output.display(),
                path.display(),
                ctx.info().name,
                t0.elapsed().as_secs_f64() * 1e3
            );
            if stats {
                println!("{}", renderer.stats());
            }
            check_validation(&ctx)
        }
        Command::Render { scene: None, demo, output, width, height, msaa, format, yaw, pitch, .. } => {
            let format: ColorFormat = format.parse()?;
            ashlar::output::check_output_path(&output, true)?;
            let t0 = Instant::now();
            let ctx = Context::new(&options(cli.validation))?;
            let desc = TargetDesc::new(width, height).format(format).samples(msaa);
            let mut renderer = Renderer::new(&ctx, desc)?;
            renderer.clear = [0.02, 0.02, 0.03, 1.0];
            let pass: Box<dyn Pass> = match demo {
                Demo::Triangle => Box::new(Triangle::new(&ctx, &desc)?),
                Demo::Cube => {
                    Box::new(Cube::new(&ctx, &desc, CubeOptions { yaw_degrees: yaw, pitch_degrees: pitch, ..Default::default() })?)
                }
                Demo::Textured => Box::new(TexturedQuad::new(&ctx, &desc)?),
            };
            renderer.render(&[pass.as_ref()])?;
            let pixels = renderer.pixels()?;
            create_parent(&output)?;
            pixels.save(&output)?;
            println!(
                "ashlar: wrote {} ({width}x{height}, {format:?}, {msaa}x MSAA) on {} in {:.1} ms",
                output.display(),
                ctx.info().name,
                t0.elapsed().as_secs_f64() * 1e3
            );
            check_validation(&ctx)
        }
    }
}

/// `--shard I/N`, or else the scheduler's environment (with `--shards N`).
fn which_shard(flag: Option<&str>, shards: Option<usize>) -> Result<Option<Shard>> {
    Ok(match flag {
        Some(s) => Some(Shard::parse(s)?),
        None => Shard::from_env(|k| std::env::var(k).ok(), shards)?,
    })
}

/// Where the frames of `ashlar render --frames`/`--cameras` come from.
enum FrameSource {
    /// `--frames N [--orbit DEGREES]`: about the scene camera's target.
    Orbit { frames: usize, degrees: f64 },
    /// `--cameras FILE`: a frame per camera, or with `--frames N` a path through them.
    Cameras { file: PathBuf, frames: Option<usize> },
}

/// `ashlar render` of many frames: what the flags asked for.
struct Many {
    scene: PathBuf,
    output: PathBuf,
    source: FrameSource,
    shard: Option<Shard>,
    no_portals: bool,
}

fn render_many(m: Many, render: RenderOptions, context: ContextOptions) -> Result<()> {
    use ashlar_harness::frames;
    let shard = m.shard;
    let desc = ashlar::scene::load::read_scene_file(&m.scene)?;
    let cameras = match &m.source {
        FrameSource::Orbit { frames, degrees } => frames::orbit(&desc.camera, *frames, *degrees)?,
        FrameSource::Cameras { file, frames: None } => frames::load_cameras(file)?,
        FrameSource::Cameras { file, frames: Some(n) } => frames::camera_path(&frames::load_cameras(file)?, *n)?,
    };
    frames::check_pattern(&m.output, cameras.len())?;
    // The description read once serves the orbit and the scene.
    let base = m.scene.parent().map(Path::to_path_buf).unwrap_or_default();
    let mut scene = Scene::from_desc(&desc, &base, &m.scene.display().to_string())?;
    scene.render.portal_culling &= !m.no_portals;
    let ctx = Context::new(&context)?;
    let bar = std::io::stderr().is_terminal().then(|| {
        let b = indicatif::ProgressBar::new(0);
        b.set_style(
            indicatif::ProgressStyle::with_template("{bar:30} {pos}/{len} frames, {elapsed} (about {eta} left)")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        b
    });
    let progress = bar.clone().map(|b| -> Box<dyn Fn(usize, usize) + Send + Sync> {
        Box::new(move |done, all| {
            b.set_length(all as u64);
            b.set_position(done as u64);
        })
    });
    let mode = format!("{render:?} portals={}", scene.render.portal_culling);
    let opts = frames::FramesOptions { shard, render, mode, progress };
    let run = frames::render_frames(&ctx, &mut scene, &m.scene, &cameras, &m.output, &opts);
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    let run = run?;
    let what = match shard {
        Some(s) => format!("shard {s}: {} of {} frames", run.owned, cameras.len()),
        None => format!("{} frames", cameras.len()),
    };
    println!(
        "ashlar render: {what} ({} rendered, {} already there) from {} on {} in {:.1} s; record: {}{}",
        run.rendered,
        run.skipped,
        m.scene.display(),
        ctx.info().name,
        run.doc.seconds,
        run.record.display(),
        if shard.is_some() { " (join the shards with `ashlar merge`)" } else { "" }
    );
    check_validation(&ctx)
}

fn create_parent(output: &std::path::Path) -> Result<()> {
    if let Some(dir) = output.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    Ok(())
}

/// `r,g,b` in linear RGB, each finite and non-negative.
fn parse_color(text: &str) -> anyhow::Result<[f32; 3]> {
    let parts: Vec<f32> = text
        .split(',')
        .map(|p| p.trim().parse::<f32>())
        .collect::<Result<_, _>>()
        .map_err(|e| anyhow::anyhow!("--wireframe {text:?}: {e}"))?;
    match parts[..] {
        [r, g, b] if parts.iter().all(|c| c.is_finite() && *c >= 0.0) => Ok([r, g, b]),
        _ => anyhow::bail!("--wireframe {text:?}: give three finite non-negative numbers r,g,b"),
    }
}

/// A report folder must be a folder (or not exist yet): checked before any rendering.
fn check_output_dir(out: &std::path::Path) -> Result<()> {
    if out.exists() && !out.is_dir() {
        anyhow::bail!("output folder {}: exists and is not a folder", out.display());
    }
    Ok(())
}

/// A sweep's table, CSV and plots into `out`, and the table printed.
fn write_sweep(points: &[sweep::Point], title: &str, out: &Path) -> Result<()> {
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let table = sweep::table(points);
    ashlar::output::write_file(&out.join("table.md"), table.as_bytes())?;
    ashlar::output::write_file(&out.join("sweep.csv"), sweep::csv(points).as_bytes())?;
    sweep::plot(points, title, &out.join("sweep.png"), &out.join("sweep.svg"))?;
    println!("{title}\n{table}wrote {}/{{table.md,sweep.csv,sweep.png,sweep.svg}}", out.display());
    Ok(())
}

/// The harness's exit codes for a scheduler's retry policy: 0 pass, 1 a picture failed,
/// 2 bad input (do not retry), 3 a device or machine failure (retry).
#[derive(Debug)]
struct Exit(u8, String);

impl std::fmt::Display for Exit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.1)
    }
}

impl std::error::Error for Exit {}

fn exit_with(code: u8, message: String) -> Result<()> {
    if code == 0 {
        Ok(())
    } else {
        Err(Exit(code, message).into())
    }
}

/// An error's exit code: its own for `Exit`; 3 for a device or machine failure; 2 for bad
/// input and anything else (a flag, a file).
fn exit_code(e: &anyhow::Error) -> u8 {
    if let Some(Exit(code, _)) = e.downcast_ref::<Exit>() {
        return *code;
    }
    match e.downcast_ref::<ashlar::Error>().map(ashlar::Error::failure) {
        Some(ashlar::Failure::Device) => 3,
        _ => 2,
    }
}

fn check_validation(ctx: &Context) -> Result<()> {
    let (errors, warnings) = (ctx.report().errors(), ctx.report().warnings());
    if errors > 0 || warnings > 0 {
        anyhow::bail!("the validation layer reported {errors} error(s) and {warnings} warning(s)");
    }
    Ok(())
}

fn info() -> Result<()> {
    let devices = list_devices()?;
    if devices.is_empty() {
        anyhow::bail!(ashlar::Error::NoDevice);
    }
    for (c, i) in devices {
        println!("[{}] {} ({:?})", c.index, c.name, c.kind);
        match &c.unusable {
            None => println!("    usable by Ashlar"),
            Some(why) => println!("    not usable: {why}"),
        }
        println!("    Vulkan {}, driver {}", i.api_version, i.driver);
        println!("    MSAA sample counts (colour and depth): {:?}", i.msaa_counts);
        println!("    max 2D image dimension: {}", i.max_image_dimension_2d);
        println!("    max sampler anisotropy: {}", i.max_anisotropy);
        println!("    tessellation shaders: {} (max level {})", i.tessellation, i.max_tessellation_level);
        println!("    max push constants: {} bytes", i.max_push_constants_size);
        println!("    largest device-local heap: {:.1} MiB", i.device_local_bytes as f64 / (1u64 << 20) as f64);
    }
    Ok(())
}

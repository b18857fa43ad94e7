//! Curves and surfaces: each cubic form (and a NURBS) through the same seven points with
//! their control polygons; the Newell teaset tessellated on the GPU, beside its wireframe
//! (the CPU mesh drawn as lines of its triangle edges); a height field; metaballs
//! polygonized by surface nets. `cargo run --release --example curves_and_surfaces` writes
//! out/curves_and_surfaces.png (a sheet four wide, 240 x 180 each).

use ashlar::curves::{CurveBasis, CurveDesc, CurveStyle};
use ashlar::output::{tile, Pixels};
use ashlar::render::SceneRenderer;
use ashlar::scene::height_field::{HeightFieldDesc, HeightFunction};
use ashlar::scene::implicit::{ImplicitDesc, ImplicitFunction};
use ashlar::scene::*;
use ashlar::{Context, ContextOptions};

const POINTS: [[f64; 3]; 7] =
    [[-1.5, -0.5, 0.0], [-1.0, 0.6, 0.0], [-0.4, -0.6, 0.0], [0.0, 0.2, 0.0], [0.5, 0.7, 0.0], [1.0, -0.4, 0.0], [1.5, 0.4, 0.0]];

fn base(eye: [f64; 3], target: [f64; 3], up: [f64; 3]) -> SceneDesc {
    SceneDesc {
        output: OutputDesc { width: 240, height: 180, msaa: 4, background: vec![0.08, 0.08, 0.1, 1.0], ..Default::default() },
        camera: CameraDesc { eye, target, up, fov_y: 40.0, ..Default::default() },
        materials: [("m".to_string(), MaterialDesc { model: ShadingModel::BlinnPhong, diffuse: [0.8, 0.6, 0.35], ..Default::default() })]
            .into(),
        lights: vec![
            LightDesc { kind: LightKind::Ambient, color: [0.15; 3], ..Default::default() },
            LightDesc { kind: LightKind::Directional, direction: [-0.4, -0.7, -0.6], ..Default::default() },
        ],
        ..Default::default()
    }
}

fn main() -> anyhow::Result<()> {
    let ctx = Context::new(&ContextOptions::default())?;
    let assets = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets");
    let mut sheet = Vec::new();
    let mut render = |d: &SceneDesc| -> anyhow::Result<()> {
        let scene = Scene::from_desc(d, &assets, "curves_and_surfaces")?;
        let mut r = SceneRenderer::new(&ctx, &scene)?;
        sheet.push(r.render(&scene)?.to_rgba8());
        println!(
            "{}",
            r.stats()
                .to_string()
                .lines()
                .filter(|l| l.contains("patches") || l.contains("line segments") || l.contains("triangles"))
                .collect::<Vec<_>>()
                .join("; ")
        );
        Ok(())
    };
    for basis in
        [CurveBasis::Interpolating, CurveBasis::Hermite, CurveBasis::Bezier, CurveBasis::Bspline, CurveBasis::CatmullRom, CurveBasis::Nurbs]
    {
        let n = if basis == CurveBasis::Hermite { 6 } else { 7 };
        let mut d = base([0.0, 0.0, 4.0], [0.0; 3], [0.0, 1.0, 0.0]);
        d.curves = vec![CurveDesc {
            basis,
            points: POINTS[..n].to_vec(),
            color: [1.0, 0.85, 0.2],
            show_control: true,
            width: Some(2.0),
            ..Default::default()
        }];
        render(&d)?;
    }
    let teaset = [
        ("teapot.bpt", [0.0, -7.0, 3.0], [0.0, 0.0, 1.3], [0.0, 0.0, 1.0]),
        ("teacup.bpt", [0.0, 2.4, -2.6], [0.0, 0.35, 0.0], [0.0, 1.0, 0.0]),
        ("teaspoon.bpt", [0.6, -0.7, 1.9], [0.0, -0.4, 0.0], [0.0, 1.0, 0.0]),
    ];
    for (file, eye, target, up) in teaset {
        let mut d = base(eye, target, up);
        d.objects = vec![ObjectDesc {
            mesh: MeshDesc { patches: Some(file.into()), patch_level: 8, ..Default::default() },
            material: "m".into(),
            ..Default::default()
        }];
        d.tessellation.target_px = Some(0.25);
        render(&d)?;
    }
    // The teapot's wireframe: the CPU mesh at level 6, its triangle edges as lines.
    let text = std::fs::read_to_string(assets.join("teapot.bpt"))?;
    let mesh = patches::tessellate(&patches::parse(&text).map_err(anyhow::Error::msg)?, 6);
    let mut d = base([0.0, -7.0, 3.0], [0.0, 0.0, 1.3], [0.0, 0.0, 1.0]);
    d.curves = mesh
        .indices
        .chunks_exact(3)
        .flat_map(|t| [(t[0], t[1]), (t[1], t[2])])
        .map(|(a, b)| {
            let (p, q) = (mesh.positions[a as usize].map(f64::from), mesh.positions[b as usize].map(f64::from));
            CurveDesc {
                basis: CurveBasis::Bezier,
                points: vec![p, p, q, q],
                color: [0.6, 0.8, 1.0],
                width: Some(1.0),
                ..Default::default()
            }
        })
        .collect();
    render(&d)?;
    let mut d = base([0.0, 2.0, 3.0], [0.0, 0.0, 0.0], [0.0, 1.0, 0.0]);
    d.objects = vec![ObjectDesc {
        mesh: MeshDesc {
            height_field: Some(HeightFieldDesc { function: Some(HeightFunction::Waves), ..Default::default() }),
            ..Default::default()
        },
        material: "m".into(),
        ..Default::default()
    }];
    render(&d)?;
    let mut d = base([0.0, 0.8, 3.2], [0.0, 0.2, 0.0], [0.0, 1.0, 0.0]);
    let balls = vec![[-0.5, 0.0, 0.0, 0.5], [0.5, 0.1, 0.0, 0.45], [0.0, 0.6, 0.2, 0.35]];
    d.objects = vec![ObjectDesc {
        mesh: MeshDesc {
            implicit: Some(ImplicitDesc { function: ImplicitFunction::Metaballs, balls, resolution: 64, ..Default::default() }),
            ..Default::default()
        },
        material: "m".into(),
        ..Default::default()
    }];
    render(&d)?;
    let mut d = base([0.0, 1.0, 4.0], [0.0; 3], [0.0, 1.0, 0.0]);
    d.curves = vec![CurveDesc {
        basis: CurveBasis::CatmullRom,
        points: POINTS.to_vec(),
        style: CurveStyle::Tube,
        width: Some(0.12),
        material: Some("m".into()),
        ..Default::default()
    }];
    render(&d)?;
    std::fs::create_dir_all("out")?;
    Pixels::Ldr(tile(&sheet, 4)).save("out/curves_and_surfaces.png".as_ref())?;
    println!("wrote out/curves_and_surfaces.png");
    Ok(())
}

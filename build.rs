//! Compiles every GLSL shader under `shaders/` to SPIR-V with shaderc and embeds the result.
//!
//! GLSL is the single source of truth: nothing is compiled at run time. A GLSL error fails
//! the build with the file and line shaderc reports.
//!
//! A shader may declare build-time variants in a comment line of its own:
//! `// variants: shadows=SHADOWS | normal=NORMAL_MAP` compiles `forward.frag` as is and in
//! every combination of the listed features: `forward.shadows.frag` with `#define SHADOWS`,
//! `forward.normal.frag`, `forward.shadows.normal.frag` (names in the listed order). So a
//! scene that needs no shadows gets a shader without shadow bindings at all.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::{env, fs};

/// The numbers GLSL and Rust share (`src/shader_ids.rs`), for the generated `ids.glsl`.
#[allow(dead_code)]
mod ids {
    include!("src/shader_ids.rs");
}

const STAGES: &[(&str, shaderc::ShaderKind)] = &[
    ("vert", shaderc::ShaderKind::Vertex),
    ("frag", shaderc::ShaderKind::Fragment),
    ("comp", shaderc::ShaderKind::Compute),
    ("tesc", shaderc::ShaderKind::TessControl),
    ("tese", shaderc::ShaderKind::TessEvaluation),
    ("geom", shaderc::ShaderKind::Geometry),
];

fn main() {
    let root = PathBuf::from(env::var("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR"));
    let shader_dir = root.join("shaders");
    let include_dir = shader_dir.join("include");
    let out_dir = PathBuf::from(env::var("OUT_DIR").expect("cargo sets OUT_DIR"));
    println!("cargo:rerun-if-changed=shaders");
    println!("cargo:rerun-if-changed=src/shader_ids.rs");
    let generated = out_dir.join("generated");
    fs::create_dir_all(&generated).expect("create OUT_DIR/generated");
    fs::write(generated.join("ids.glsl"), ids_header()).expect("write ids.glsl");

    let mut sources: Vec<PathBuf> = fs::read_dir(&shader_dir)
        .expect("shaders/ must exist")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| stage_of(p).is_some())
        .collect();
    sources.sort();

    let compiler = shaderc::Compiler::new().expect("shaderc compiler");
    let mut failures = Vec::new();
    let mut table = String::from("/// Every shader under `shaders/`, by file name, as SPIR-V bytes.\n");
    table.push_str("pub static ALL: &[(&str, &[u8])] = &[\n");

    for path in &sources {
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let kind = stage_of(path).unwrap();
        let text = fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let mut builds = vec![(name.clone(), Vec::new())];
        for (variant, defines) in variants(&text) {
            let (stem, ext) = name.rsplit_once('.').unwrap();
            builds.push((format!("{stem}.{variant}.{ext}"), defines));
        }
        for (out_name, defines) in builds {
            let mut opts = shaderc::CompileOptions::new().expect("shaderc options");
            opts.set_target_env(shaderc::TargetEnv::Vulkan, shaderc::EnvVersion::Vulkan1_3 as u32);
            if kind == shaderc::ShaderKind::Compute {
                // SPIR-V 1.6 states the workgroup size with LocalSizeId, which rspirv-reflect
                // cannot parse; 1.5 keeps the plain LocalSize (Vulkan 1.3 accepts both).
                opts.set_target_spirv(shaderc::SpirvVersion::V1_5);
            }
            opts.set_optimization_level(shaderc::OptimizationLevel::Performance);
            opts.set_generate_debug_info();
            opts.set_warnings_as_errors();
            for d in &defines {
                opts.add_macro_definition(d, None);
            }
            let dirs = [include_dir.clone(), generated.clone()];
            opts.set_include_callback(move |requested, _ty, from, _depth| resolve_include(&dirs, requested, from));
            let shown = format!("shaders/{name}");
            match compiler.compile_into_spirv(&text, kind, &shown, "main", Some(&opts)) {
                Ok(art) => {
                    let spv = out_dir.join(format!("{out_name}.spv"));
                    fs::write(&spv, art.as_binary_u8()).expect("write SPIR-V");
                    writeln!(table, "    ({out_name:?}, include_bytes!({:?})),", spv.display().to_string()).unwrap();
                }
                Err(e) => failures.push(format!("{out_name} (defines {defines:?}): {e}")),
            }
        }
    }
    table.push_str("];\n");

    // The benchmarks' peer programs draw with shaders of their own (benches/shaders/): compiled
    // here too, into OUT_DIR/peer/, but not embedded in the library.
    let peer_dir = root.join("benches/shaders");
    println!("cargo:rerun-if-changed=benches/shaders");
    let peer_out = out_dir.join("peer");
    fs::create_dir_all(&peer_out).expect("create OUT_DIR/peer");
    for path in fs::read_dir(&peer_dir).into_iter().flatten().filter_map(|e| e.ok().map(|e| e.path())) {
        let Some(kind) = stage_of(&path) else { continue };
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let text = fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let mut opts = shaderc::CompileOptions::new().expect("shaderc options");
        opts.set_target_env(shaderc::TargetEnv::Vulkan, shaderc::EnvVersion::Vulkan1_3 as u32);
        opts.set_optimization_level(shaderc::OptimizationLevel::Performance);
        opts.set_warnings_as_errors();
        match compiler.compile_into_spirv(&text, kind, &format!("benches/shaders/{name}"), "main", Some(&opts)) {
            Ok(art) => fs::write(peer_out.join(format!("{name}.spv")), art.as_binary_u8()).expect("write SPIR-V"),
            Err(e) => failures.push(format!("benches/shaders/{name}: {e}")),
        }
    }

    if !failures.is_empty() {
        for f in &failures {
            for line in f.lines() {
                println!("cargo:warning={line}");
            }
        }
        eprintln!("GLSL compilation failed:\n{}", failures.join("\n"));
        std::process::exit(1);
    }
    fs::write(out_dir.join("shaders.rs"), table).expect("write shaders.rs");
}

/// `// variants: a=X | b=Y,Z` -> every non-empty combination, in order:
/// [("a", [X]), ("b", [Y, Z]), ("a.b", [X, Y, Z])]
fn variants(text: &str) -> Vec<(String, Vec<String>)> {
    let features: Vec<(String, Vec<String>)> = text
        .lines()
        .filter_map(|l| l.trim().strip_prefix("// variants:"))
        .flat_map(|rest| rest.split('|').map(str::trim).collect::<Vec<_>>())
        .filter_map(|v| v.split_once('='))
        .map(|(name, defs)| (name.trim().to_string(), defs.split(',').map(|d| d.trim().to_string()).collect()))
        .collect();
    (1u32..(1 << features.len()))
        .map(|mask| {
            let chosen: Vec<_> = features.iter().enumerate().filter(|(i, _)| mask & (1 << i) != 0).map(|(_, f)| f).collect();
            let name = chosen.iter().map(|(n, _)| n.as_str()).collect::<Vec<_>>().join(".");
            (name, chosen.iter().flat_map(|(_, d)| d.clone()).collect())
        })
        .collect()
}

fn stage_of(path: &Path) -> Option<shaderc::ShaderKind> {
    let ext = path.extension()?.to_str()?;
    STAGES.iter().find(|(e, _)| *e == ext).map(|(_, k)| *k)
}

/// An include from shaders/include, or a generated header (`ids.glsl`) from OUT_DIR.
fn resolve_include(dirs: &[PathBuf; 2], requested: &str, from: &str) -> shaderc::IncludeCallbackResult {
    let shown = ["shaders/include", "generated"];
    for (dir, shown) in dirs.iter().zip(shown) {
        if let Ok(content) = fs::read_to_string(dir.join(requested)) {
            return Ok(shaderc::ResolvedInclude { resolved_name: format!("{shown}/{requested}"), content });
        }
    }
    Err(format!("{from}: cannot include {requested:?}: not in shaders/include, nor generated"))
}

/// `ids.glsl`: every constant of `src/shader_ids.rs` as a GLSL constant, guarded so that
/// several headers may include it.
fn ids_header() -> String {
    let mut h = String::from("// Generated by build.rs from src/shader_ids.rs: edit that file, not this.\n");
    h.push_str("#ifndef ASHLAR_IDS_GLSL\n#define ASHLAR_IDS_GLSL\n");
    for (name, value) in ids::GLSL {
        writeln!(h, "const uint {name} = {value}u;").unwrap();
    }
    h.push_str("#endif\n");
    h
}

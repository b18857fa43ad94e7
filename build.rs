//! Compiles every GLSL shader under `shaders/` to SPIR-V with shaderc and embeds the result,
//! with a Rust type for each shader's variant space.
//!
//! GLSL is the single source of truth: nothing is compiled at run time. A GLSL error fails
//! the build with the file and line shaderc reports.
//!
//! A shader may declare build-time variants in a comment line of its own:
//! `// variants: shadows=SHADOWS | accel={bvh, spheres=ACCEL_SPHERES, grid=ACCEL_GRID}`.
//! `name=DEFINE` is a flag (a `bool` field); `name={a, b=DEFINE, ...}` is a group of mutually
//! exclusive choices (an enum shared by every shader that declares a group of that name,
//! defaulting to its first member, which usually defines nothing). Every combination is
//! compiled, and only those: `forward.frag`, `forward.shadows.frag`, `whitted.env.grid.comp`
//! (flags on and non-default members, in the listed order). `OUT_DIR/shaders.rs` holds the
//! SPIR-V table and, per shader, a constant (`MESH_VERT`) or a struct of its variant space
//! (`ForwardFrag { shadows, .. }`) that names a `Shader`: no code builds a shader's name.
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
    let mut catalogue = Catalogue::default();

    for path in &sources {
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let kind = stage_of(path).unwrap();
        let text = fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let dims = match parse_variants(&text) {
            Ok(d) => d,
            Err(e) => {
                failures.push(format!("shaders/{name}: {e}"));
                continue;
            }
        };
        let mut spirv = Vec::new();
        for (out_name, defines) in combinations(&name, &dims) {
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
                    spirv.push((out_name, spv));
                }
                Err(e) => failures.push(format!("{out_name} (defines {defines:?}): {e}")),
            }
        }
        if let Err(e) = catalogue.add(&name, dims, spirv) {
            failures.push(format!("shaders/{name}: {e}"));
        }
    }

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
    fs::write(out_dir.join("shaders.rs"), catalogue.rust()).expect("write shaders.rs");
}

/// One dimension of a shader's variant space.
enum Dim {
    /// `name=DEFINE`: on or off.
    Flag { name: String, define: String },
    /// `name={a, b=DEFINE, ...}`: exactly one member, the first by default.
    Group { name: String, members: Vec<(String, Option<String>)> },
}

impl Dim {
    fn arity(&self) -> usize {
        match self {
            Dim::Flag { .. } => 2,
            Dim::Group { members, .. } => members.len(),
        }
    }
}

/// The `// variants:` line of a shader, if any.
fn parse_variants(text: &str) -> Result<Vec<Dim>, String> {
    let Some(line) = text.lines().find_map(|l| l.trim().strip_prefix("// variants:")) else { return Ok(Vec::new()) };
    let ident = |s: &str| !s.is_empty() && s.chars().all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_');
    let mut dims = Vec::new();
    for item in line.split('|').map(str::trim) {
        let (name, value) = item.split_once('=').ok_or_else(|| format!("variant {item:?} is not name=DEFINE or name={{...}}"))?;
        let (name, value) = (name.trim(), value.trim());
        if !ident(name) || dims.iter().any(|d: &Dim| matches!(d, Dim::Flag { name: n, .. } | Dim::Group { name: n, .. } if n == name)) {
            return Err(format!("variant name {name:?} is not a new lower-case identifier"));
        }
        if let Some(inner) = value.strip_prefix('{').and_then(|v| v.strip_suffix('}')) {
            let mut members = Vec::new();
            for m in inner.split(',').map(str::trim) {
                let (member, define) = match m.split_once('=') {
                    Some((a, d)) => (a.trim(), Some(d.trim().to_string())),
                    None => (m, None),
                };
                if !ident(member) || members.iter().any(|(n, _)| n == member) {
                    return Err(format!("group {name}: member {member:?} is not a new lower-case identifier"));
                }
                members.push((member.to_string(), define));
            }
            if members.len() < 2 {
                return Err(format!("group {name} has fewer than two members"));
            }
            dims.push(Dim::Group { name: name.to_string(), members });
        } else {
            dims.push(Dim::Flag { name: name.to_string(), define: value.to_string() });
        }
    }
    Ok(dims)
}

/// Every combination of `dims`, by index (the first dimension varies fastest): its file name
/// (`forward.shadows.frag`: flags on and non-default members, in order) and its defines.
fn combinations(file: &str, dims: &[Dim]) -> Vec<(String, Vec<String>)> {
    let (stem, ext) = file.rsplit_once('.').unwrap();
    let count: usize = dims.iter().map(Dim::arity).product();
    (0..count)
        .map(|index| {
            let (mut name, mut defines, mut rest) = (stem.to_string(), Vec::new(), index);
            for d in dims {
                let value = rest % d.arity();
                rest /= d.arity();
                match d {
                    Dim::Flag { name: n, define } if value == 1 => {
                        name.push_str(&format!(".{n}"));
                        defines.push(define.clone());
                    }
                    Dim::Group { members, .. } if value > 0 => {
                        name.push_str(&format!(".{}", members[value].0));
                        defines.extend(members[value].1.clone());
                    }
                    _ => {}
                }
            }
            (format!("{name}.{ext}"), defines)
        })
        .collect()
}

/// `forward_shadow` -> `ForwardShadow`.
fn pascal(s: &str) -> String {
    s.split(['_', '.']).map(|w| w[..1].to_uppercase() + &w[1..]).collect()
}

/// The generated Rust: the SPIR-V table, and a type or constant per shader.
#[derive(Default)]
struct Catalogue {
    table: String,
    types: String,
    entries: usize,
    /// Groups by name, with their members: one enum each, shared by every shader.
    groups: Vec<(String, Vec<String>)>,
}

impl Catalogue {
    fn add(&mut self, file: &str, dims: Vec<Dim>, spirv: Vec<(String, PathBuf)>) -> Result<(), String> {
        let base = self.entries;
        for (name, spv) in &spirv {
            writeln!(self.table, "    ({name:?}, include_bytes!({:?})),", spv.display().to_string()).unwrap();
        }
        self.entries += spirv.len();
        if spirv.len() != dims.iter().map(Dim::arity).product::<usize>() {
            return Ok(()); // a compile error, reported already
        }
        let t = &mut self.types;
        if dims.is_empty() {
            let constant = file.replace('.', "_").to_uppercase();
            writeln!(t, "/// `shaders/{file}`.\npub const {constant}: Shader = Shader({base});").unwrap();
            return Ok(());
        }
        let ty = pascal(file);
        writeln!(t, "/// The variants of `shaders/{file}`; every value names a compiled shader.").unwrap();
        writeln!(t, "#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Default)]\npub struct {ty} {{").unwrap();
        for d in &dims {
            match d {
                Dim::Flag { name, define } => writeln!(t, "    /// `#define {define}`\n    pub {name}: bool,").unwrap(),
                Dim::Group { name, .. } => writeln!(t, "    pub {name}: {},", pascal(name)).unwrap(),
            }
        }
        // The first dimension varies fastest, as `combinations` numbers them.
        let mut terms = vec![base.to_string()];
        let mut radix = 1;
        for d in &dims {
            let n = match d {
                Dim::Flag { name, .. } | Dim::Group { name, .. } => name,
            };
            terms.push(if radix == 1 { format!("self.{n} as u16") } else { format!("self.{n} as u16 * {radix}") });
            radix *= d.arity();
        }
        let sum = terms.join(" + ");
        writeln!(t, "}}\n\nimpl {ty} {{\n    pub const fn shader(self) -> Shader {{\n        Shader({sum})\n    }}\n}}\n").unwrap();
        writeln!(t, "impl From<{ty}> for Shader {{\n    fn from(v: {ty}) -> Shader {{\n        v.shader()\n    }}\n}}\n").unwrap();
        for d in dims {
            if let Dim::Group { name, members } = d {
                let members: Vec<String> = members.into_iter().map(|(m, _)| m).collect();
                match self.groups.iter().find(|(n, _)| *n == name) {
                    Some((_, seen)) if *seen != members => {
                        return Err(format!("group {name} has members {members:?} here but {seen:?} in another shader"))
                    }
                    Some(_) => {}
                    None => self.groups.push((name, members)),
                }
            }
        }
        Ok(())
    }

    fn rust(&self) -> String {
        let mut r = String::from("// Generated by build.rs from the shaders' `// variants:` lines.\n\n");
        writeln!(r, "/// Every compiled shader, by `Shader` index: its file name and SPIR-V.").unwrap();
        writeln!(r, "static TABLE: &[(&str, &[u8])] = &[\n{}];\n", self.table).unwrap();
        r.push_str(&self.types);
        for (name, members) in &self.groups {
            writeln!(r, "/// The `{name}` group of the shaders that declare it: one member at a time.").unwrap();
            writeln!(r, "#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Default)]\npub enum {} {{", pascal(name))
                .unwrap();
            for (i, m) in members.iter().enumerate() {
                writeln!(r, "    {}{} = {i},", if i == 0 { "#[default]\n    " } else { "" }, pascal(m)).unwrap();
            }
            writeln!(r, "}}\n").unwrap();
        }
        r
    }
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

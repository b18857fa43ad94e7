//! The fuzz targets' regression test, on the stable toolchain: every seed of `fuzz/corpus/`,
//! every input of `fuzz/found/` (the coverage-guided runs' corpora, minimized to a set that
//! covers the same features) and every input kept in `fuzz/regressions/` (crashes the
//! fuzzers found, each fixed) through
//! its entry point (`ashlar::fuzz_targets`), then a bounded number of deterministic
//! mutations of each seed (bit flips, byte runs, truncations, splices, numbers made huge):
//! none may panic. The coverage-guided runs are `cargo +nightly fuzz run TARGET`
//! (docs/fuzzing.md).

use std::path::PathBuf;

type Target = fn(&[u8]);

const TARGETS: [(&str, Target); 6] = [
    ("scene_toml", ashlar::fuzz_targets::scene_toml),
    ("scene_json", ashlar::fuzz_targets::scene_json),
    ("obj", ashlar::fuzz_targets::obj),
    ("patches", ashlar::fuzz_targets::patches),
    ("texture", ashlar::fuzz_targets::texture),
    ("suite", ashlar_harness::suite::fuzz),
];

fn inputs(kind: &str, target: &str) -> Vec<(PathBuf, Vec<u8>)> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("fuzz").join(kind).join(target);
    let mut files: Vec<PathBuf> =
        std::fs::read_dir(&dir).map(|l| l.filter_map(|e| e.ok().map(|e| e.path())).filter(|p| p.is_file()).collect()).unwrap_or_default();
    files.sort();
    files.into_iter().map(|p| (p.clone(), std::fs::read(&p).unwrap())).collect()
}

fn run(target: Target, name: &str, data: &[u8], what: &str) {
    let ok = std::panic::catch_unwind(|| target(data));
    if ok.is_err() {
        // Kept where the next step can find it: copy it into fuzz/regressions/NAME/ once fixed.
        let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/test-output/fuzz-failures");
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join(format!(
            "{name}-{:016x}",
            data.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, b| (h ^ *b as u64).wrapping_mul(0x100_0000_01b3))
        ));
        std::fs::write(&file, data).unwrap();
        panic!("fuzz target {name} panicked on {what} ({} bytes), kept as {}", data.len(), file.display());
    }
}

struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }

    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

/// One mutation of `seed` (`other` another seed of the target, for splices).
fn mutate(r: &mut Rng, seed: &[u8], other: &[u8]) -> Vec<u8> {
    let mut d = seed.to_vec();
    for _ in 0..1 + r.below(4) {
        let at = r.below(d.len());
        match r.below(7) {
            0 if !d.is_empty() => d[at] ^= 1 << r.below(8),
            1 if !d.is_empty() => d[at] = r.next() as u8,
            2 => d.truncate(at),
            3 => {
                let from = r.below(other.len());
                let len = r.below(other.len() - from.min(other.len()) + 1).min(256);
                let piece = other[from..(from + len).min(other.len())].to_vec();
                d.splice(at..at, piece);
            }
            4 => {
                // A number made huge, negative or not a number: where limits are checked.
                let n = [&b"1e308"[..], b"-1", b"4294967295", b"99999999999", b"nan", b"0", b"65536"][r.below(7)];
                d.splice(at..at, n.iter().copied());
            }
            5 if d.len() > 1 => {
                let (a, b) = (r.below(d.len()), r.below(d.len()));
                let (a, b) = (a.min(b), a.max(b));
                let run = d[a..b].to_vec();
                d.splice(b..b, run);
            }
            _ if !d.is_empty() => {
                d.remove(at.min(d.len() - 1));
            }
            _ => {}
        }
    }
    d
}

#[test]
fn every_seed_and_kept_crash_and_their_mutations_pass_every_target() {
    let mut total = 0;
    for (name, target) in TARGETS {
        let seeds = inputs("corpus", name);
        assert!(!seeds.is_empty(), "fuzz/corpus/{name} has seeds");
        for (path, data) in seeds.iter().chain(&inputs("found", name)).chain(&inputs("regressions", name)) {
            run(target, name, data, &path.display().to_string());
            total += 1;
        }
        let mut r = Rng(0x9E37_79B9_7F4A_7C15 ^ name.len() as u64);
        for k in 0..400 {
            let (_, seed) = &seeds[k % seeds.len()];
            let (_, other) = &seeds[r.below(seeds.len())];
            let data = mutate(&mut r, seed, other);
            run(target, name, &data, &format!("mutation {k} of a seed"));
            total += 1;
        }
    }
    println!("{total} inputs through the fuzz targets");
}

/// The bounded-time run CI does in place of libFuzzer (no nightly toolchain there): each
/// target gets ASHLAR_FUZZ_SECONDS (2 by default) of mutations stacked on the seeds and on
/// earlier mutants, from a seed that changes every run and is printed, so that a failure
/// reproduces with ASHLAR_FUZZ_SEED (and the failing input is kept, see `run`).
#[test]
fn every_target_takes_mutations_for_a_bounded_time() {
    let seconds: f64 = std::env::var("ASHLAR_FUZZ_SECONDS").ok().and_then(|v| v.parse().ok()).unwrap_or(2.0);
    let seed: u64 = std::env::var("ASHLAR_FUZZ_SEED")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(1, |d| d.as_nanos() as u64) | 1);
    for (name, target) in TARGETS {
        let seeds: Vec<Vec<u8>> = inputs("corpus", name).into_iter().chain(inputs("found", name)).map(|s| s.1).collect();
        let mut r = Rng(seed ^ ((name.len() as u64) << 32) | 1);
        let mut pool: Vec<Vec<u8>> = Vec::new();
        let start = std::time::Instant::now();
        let mut runs = 0u64;
        while start.elapsed().as_secs_f64() < seconds {
            let base = if pool.is_empty() || r.below(2) == 0 { &seeds[r.below(seeds.len())] } else { &pool[r.below(pool.len())] };
            let other = &seeds[r.below(seeds.len())];
            let data = mutate(&mut r, base, other);
            run(target, name, &data, &format!("mutation {runs} from ASHLAR_FUZZ_SEED={seed}"));
            runs += 1;
            // A small pool of recent mutants, so that mutations stack a few deep.
            if data.len() <= 1 << 16 {
                if pool.len() < 64 {
                    pool.push(data);
                } else {
                    let at = r.below(pool.len());
                    pool[at] = data;
                }
            }
        }
        println!("{name}: {runs} mutations in {seconds} s ({:.0}/s), ASHLAR_FUZZ_SEED={seed}", runs as f64 / seconds.max(1e-9));
    }
}

/// Files a hostile scene may name: a device that never ends, a file of gigabytes (an OBJ of
/// 10^8 faces would be some 3 GB), documents nested past any parser's stack. Each gets an
/// error naming the file, at once, without reading or allocating the whole.
#[test]
fn hostile_files_get_errors_not_hangs_or_allocations() {
    use ashlar::scene::*;
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/test-output/hostile");
    std::fs::create_dir_all(&dir).unwrap();
    let scene_with = |mesh: MeshDesc, map: Option<&str>| {
        let mut d = SceneDesc::default();
        let m = MaterialDesc { diffuse_map: map.map(|f| TextureDesc { file: f.into(), ..Default::default() }), ..Default::default() };
        d.materials.insert("m".into(), m);
        d.objects.push(ObjectDesc { mesh: MeshDesc { uv: UvSource::Planar, ..mesh }, material: "m".into(), ..Default::default() });
        Scene::from_desc(&d, &dir, "hostile").map(|_| ()).unwrap_err().to_string()
    };
    let e = scene_with(MeshDesc { obj: Some("/dev/zero".into()), ..Default::default() }, None);
    assert!(e.contains("/dev/zero") && e.contains("not a regular file"), "{e}");
    let e = scene_with(MeshDesc { primitive: Some(Primitive::Cube), ..Default::default() }, Some("/dev/zero"));
    assert!(e.contains("/dev/zero") && e.contains("not a regular file"), "{e}");
    // A sparse file claiming 2 GiB: refused by its size, never read.
    let huge = dir.join("huge.obj");
    std::fs::File::create(&huge).unwrap().set_len(2 << 30).unwrap();
    let e = scene_with(MeshDesc { obj: Some(huge.clone()), ..Default::default() }, None);
    assert!(e.contains("huge.obj") && e.contains("more than the"), "{e}");
    let huge_scene = dir.join("huge.toml");
    std::fs::File::create(&huge_scene).unwrap().set_len(1 << 30).unwrap();
    let e = Scene::load(&huge_scene).map(|_| ()).unwrap_err().to_string();
    assert!(e.contains("more than the"), "{e}");
    std::fs::remove_file(&huge).ok();
    std::fs::remove_file(&huge_scene).ok();
    // Nested 100,000 deep: an error from the parser's depth limit, not a stack overflow.
    let deep_json = format!("{{\"objects\": {}{}}}", "[".repeat(100_000), "]".repeat(100_000));
    assert!(load::parse_json(&deep_json).is_err());
    let deep_toml = format!("x = {}{}\n", "[".repeat(100_000), "]".repeat(100_000));
    assert!(load::parse_toml(&deep_toml).is_err());
    ashlar::fuzz_targets::scene_json(deep_json.as_bytes());
    ashlar::fuzz_targets::scene_toml(deep_toml.as_bytes());
}

/// A scene file can ask for more geometry than any machine holds (a thousand distinct
/// spheres of 4096 x 4096 segments would be some 30 GB): `render.max_triangles` refuses it
/// with the object named, before anything is built where the count is known in advance, as
/// OBJ and patch files are read, and once built for the rest.
#[test]
fn scenes_asking_for_more_triangles_than_the_budget_are_refused() {
    use ashlar::scene::*;
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let load = |objects: Vec<MeshDesc>, max: Option<u64>| {
        let mut d = SceneDesc::default();
        d.materials.insert("m".into(), MaterialDesc::default());
        if let Some(m) = max {
            d.render.max_triangles = m;
        }
        d.objects = objects.into_iter().map(|mesh| ObjectDesc { mesh, material: "m".into(), ..Default::default() }).collect();
        Scene::from_desc(&d, &root, "budget").map(|s| s.meshes.iter().map(|m| m.indices.len() / 3).sum::<usize>())
    };
    let sphere = |segments: u32| MeshDesc { primitive: Some(Primitive::Sphere), segments, rings: 4096, ..Default::default() };
    let many: Vec<MeshDesc> = (0..1000).map(|i| sphere(3000 + i)).collect();
    let e = load(many, None).unwrap_err().to_string();
    assert!(e.contains("objects[2].mesh") && e.contains("render.max_triangles = 67108864") && e.contains("nothing was built"), "{e}");
    // The same sphere a thousand times is one mesh: within the budget (a small one here).
    let shared: Vec<MeshDesc> = (0..1000).map(|_| MeshDesc { segments: 64, rings: 32, ..sphere(64) }).collect();
    assert_eq!(load(shared, None).unwrap(), 64 * 32 * 2 - 2 * 64, "the sphere's triangles, counted once");

    let bunny = MeshDesc { obj: Some(root.join("assets/stanford-bunny.obj")), ..Default::default() };
    let e = load(vec![bunny.clone()], Some(10_000)).unwrap_err().to_string();
    assert!(e.contains("stanford-bunny.obj") && e.contains("render.max_triangles = 10000"), "{e}");
    assert!(load(vec![bunny], Some(100_000)).is_ok());
    let teapot = MeshDesc { patches: Some(root.join("assets/teapot.bpt")), patch_level: 64, ..Default::default() };
    let e = load(vec![teapot], Some(100_000)).unwrap_err().to_string();
    assert!(e.contains("teapot.bpt") && e.contains("32 patches at patch_level 64 make 262144 triangles"), "{e}");
    let implicit = MeshDesc { implicit: Some(implicit::ImplicitDesc { resolution: 64, ..Default::default() }), ..Default::default() };
    let e = load(vec![implicit], Some(1000)).unwrap_err().to_string();
    assert!(e.contains("render.max_triangles") && e.contains("objects[0]'s"), "{e}");
    let e = load(vec![sphere(8)], Some(0)).unwrap_err().to_string();
    assert!(e.contains("render.max_triangles") && e.contains("not in 1..="), "{e}");
}

//! A generated building for portal culling: a grid of rooms, each a cell, joined by doors
//! (the portals) in walls that are opaque boxes, and furnished with random objects.
//! Every room is reachable (a random spanning tree of doors plus some more, which make
//! loops), and one row's doors are centred so that a camera can look down a chain of them.

use crate::scene::{
    CameraDesc, CellDesc, LightDesc, LightKind, MaterialDesc, MeshDesc, ObjectDesc, PortalDesc, Primitive, ScaleDesc, SceneDesc,
    ShadingModel, TransformDesc,
};

/// Room size and wall measures (world units, metres).
pub const ROOM: f64 = 4.0;
pub const HEIGHT: f64 = 3.0;
pub const WALL: f64 = 0.2;
pub const DOOR_WIDTH: f64 = 1.0;
pub const DOOR_HEIGHT: f64 = 2.2;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BuildingOptions {
    /// Rooms along x and along z.
    pub rooms: [usize; 2],
    /// Furniture per room.
    pub objects_per_room: usize,
    /// Of the walls not needed to join every room, the fraction that get a door too.
    pub extra_doors: f64,
    pub seed: u64,
    pub width: u32,
    pub height: u32,
}

impl Default for BuildingOptions {
    fn default() -> Self {
        BuildingOptions { rooms: [10, 12], objects_per_room: 25, extra_doors: 0.3, seed: 1, width: 640, height: 480 }
    }
}

/// A small deterministic generator (splitmix64): the same seed gives the same building.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }

    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
}

/// A wall between two rooms (or a room and the outside): along z at x = `at` (`along_z`) or
/// along x at z = `at`, from `from` to `from + ROOM`; a door at `door` from `from` if any.
struct Wall {
    along_z: bool,
    at: f64,
    from: f64,
    door: Option<f64>,
    /// The rooms on its sides, (i, j).
    cells: Vec<(usize, usize)>,
}

fn room(i: usize, j: usize) -> String {
    format!("room_{i}_{j}")
}

fn boxed(name: String, material: &str, center: [f64; 3], half: [f64; 3]) -> ObjectDesc {
    ObjectDesc {
        name: Some(name),
        mesh: MeshDesc { primitive: Some(Primitive::Cube), ..MeshDesc::default() },
        material: material.into(),
        transform: TransformDesc { translate: center, scale: ScaleDesc::PerAxis(half), ..TransformDesc::default() },
        instances: Vec::new(),
    }
}

/// The building as a scene description, its camera looking down the row of centred doors.
pub fn building(o: &BuildingOptions) -> SceneDesc {
    let [nx, nz] = o.rooms;
    let mut rng = Rng(o.seed);
    let mut d = SceneDesc::default();
    d.output.width = o.width;
    d.output.height = o.height;
    d.output.background = vec![0.05, 0.06, 0.1, 1.0];
    let colors: [(&str, [f32; 3]); 7] = [
        ("wall", [0.75, 0.72, 0.66]),
        ("floor", [0.45, 0.33, 0.22]),
        ("red", [0.7, 0.15, 0.12]),
        ("green", [0.2, 0.55, 0.25]),
        ("blue", [0.15, 0.3, 0.7]),
        ("yellow", [0.8, 0.7, 0.2]),
        ("grey", [0.4, 0.4, 0.42]),
    ];
    for (name, c) in colors {
        d.materials.insert(name.into(), MaterialDesc { model: ShadingModel::Lambert, diffuse: c, ..MaterialDesc::default() });
    }
    d.lights.push(LightDesc { kind: LightKind::Ambient, color: [1.0; 3], intensity: 0.25, ..LightDesc::default() });
    d.lights.push(LightDesc { kind: LightKind::Directional, direction: [-0.3, -1.0, -0.5], intensity: 0.9, ..LightDesc::default() });

    let corridor = nz / 2;
    for j in 0..nz {
        for i in 0..nx {
            let name = room(i, j);
            let (x0, z0) = (i as f64 * ROOM, j as f64 * ROOM);
            let mut objects = vec![format!("{name}_floor")];
            d.objects.push(ObjectDesc {
                name: Some(format!("{name}_floor")),
                mesh: MeshDesc { primitive: Some(Primitive::Plane), ..MeshDesc::default() },
                material: "floor".into(),
                transform: TransformDesc {
                    translate: [x0 + ROOM / 2.0, 0.0, z0 + ROOM / 2.0],
                    scale: ScaleDesc::PerAxis([ROOM / 2.0, 1.0, ROOM / 2.0]),
                    ..TransformDesc::default()
                },
                instances: Vec::new(),
            });
            let margin = WALL / 2.0 + 0.25;
            for k in 0..o.objects_per_room {
                let material = colors[2 + (rng.next() * 5.0) as usize % 5].0;
                let (sx, sz) = (rng.range(0.08, 0.4), rng.range(0.08, 0.4));
                let sy = if rng.next() < 0.15 { rng.range(0.6, 1.2) } else { rng.range(0.05, 0.5) };
                let cx = rng.range(x0 + margin + sx, x0 + ROOM - margin - sx);
                let cz = rng.range(z0 + margin + sz, z0 + ROOM - margin - sz);
                let obj_name = format!("{name}_item{k}");
                let shape = rng.next();
                let mut obj = boxed(obj_name.clone(), material, [cx, sy, cz], [sx, sy, sz]);
                if shape < 0.3 {
                    let r = sx.min(sz);
                    obj.mesh.primitive = Some(Primitive::Sphere);
                    obj.mesh.segments = 16;
                    obj.mesh.rings = 8;
                    obj.transform = TransformDesc { translate: [cx, r, cz], scale: ScaleDesc::Uniform(r), ..TransformDesc::default() };
                } else if shape < 0.5 {
                    obj.mesh.primitive = Some(Primitive::Cylinder);
                    obj.mesh.segments = 16;
                }
                d.objects.push(obj);
                objects.push(obj_name);
            }
            d.cells.push(CellDesc { name, min: [x0, 0.0, z0], max: [x0 + ROOM, HEIGHT, z0 + ROOM], objects });
        }
    }

    // Doors: a random spanning tree of the rooms (Kruskal over shuffled walls), the
    // corridor row's doors, and a fraction of the rest.
    let index = |i: usize, j: usize| j * nx + i;
    let mut parent: Vec<usize> = (0..nx * nz).collect();
    fn root(p: &mut [usize], mut x: usize) -> usize {
        while p[x] != x {
            p[x] = p[p[x]];
            x = p[x];
        }
        x
    }
    // (a, b, wall along z?) for every inner wall.
    let mut inner = Vec::new();
    for j in 0..nz {
        for i in 0..nx {
            if i + 1 < nx {
                inner.push(((i, j), (i + 1, j), true));
            }
            if j + 1 < nz {
                inner.push(((i, j), (i, j + 1), false));
            }
        }
    }
    let mut order: Vec<(f64, usize)> = inner.iter().enumerate().map(|(k, _)| (rng.next(), k)).collect();
    order.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut door = vec![false; inner.len()];
    for (_, k) in &order {
        let ((ai, aj), (bi, bj), along_z) = inner[*k];
        let (ra, rb) = (root(&mut parent, index(ai, aj)), root(&mut parent, index(bi, bj)));
        let in_corridor = along_z && aj == corridor;
        if ra != rb || in_corridor || rng.next() < o.extra_doors {
            door[*k] = true;
            parent[ra] = rb;
        }
    }
    let mut walls = Vec::new();
    for (k, &((ai, aj), (bi, bj), along_z)) in inner.iter().enumerate() {
        let (at, from) = if along_z { (bi as f64 * ROOM, aj as f64 * ROOM) } else { (bj as f64 * ROOM, ai as f64 * ROOM) };
        let centred = along_z && aj == corridor;
        let offset =
            if centred || rng.next() < 0.4 { ROOM / 2.0 } else { rng.range(0.4 + DOOR_WIDTH / 2.0, ROOM - 0.4 - DOOR_WIDTH / 2.0) };
        walls.push(Wall { along_z, at, from, door: door[k].then_some(offset), cells: vec![(ai, aj), (bi, bj)] });
    }
    for j in 0..nz {
        walls.push(Wall { along_z: true, at: 0.0, from: j as f64 * ROOM, door: None, cells: vec![(0, j)] });
        walls.push(Wall { along_z: true, at: nx as f64 * ROOM, from: j as f64 * ROOM, door: None, cells: vec![(nx - 1, j)] });
    }
    for i in 0..nx {
        walls.push(Wall { along_z: false, at: 0.0, from: i as f64 * ROOM, door: None, cells: vec![(i, 0)] });
        walls.push(Wall { along_z: false, at: nz as f64 * ROOM, from: i as f64 * ROOM, door: None, cells: vec![(i, nz - 1)] });
    }
    for (k, w) in walls.iter().enumerate() {
        // A piece of the wall from `a` to `b` along it, from `y0` to `y1` up.
        let piece = |a: f64, b: f64, y0: f64, y1: f64| -> ([f64; 3], [f64; 3]) {
            let (c, h) = ((a + b) / 2.0, (b - a) / 2.0);
            let (cy, hy) = ((y0 + y1) / 2.0, (y1 - y0) / 2.0);
            if w.along_z {
                ([w.at, cy, w.from + c], [WALL / 2.0, hy, h])
            } else {
                ([w.from + c, cy, w.at], [h, hy, WALL / 2.0])
            }
        };
        let pieces = match w.door {
            None => vec![piece(0.0, ROOM, 0.0, HEIGHT)],
            Some(c) => {
                let (a, b) = (c - DOOR_WIDTH / 2.0, c + DOOR_WIDTH / 2.0);
                let at = |t: f64, y: f64| if w.along_z { [w.at, y, w.from + t] } else { [w.from + t, y, w.at] };
                d.portals.push(PortalDesc {
                    cells: [room(w.cells[0].0, w.cells[0].1), room(w.cells[1].0, w.cells[1].1)],
                    points: vec![at(a, 0.0), at(b, 0.0), at(b, DOOR_HEIGHT), at(a, DOOR_HEIGHT)],
                });
                vec![piece(0.0, a, 0.0, HEIGHT), piece(b, ROOM, 0.0, HEIGHT), piece(a, b, DOOR_HEIGHT, HEIGHT)]
            }
        };
        for (p, (center, half)) in pieces.into_iter().enumerate() {
            let name = format!("wall{k}_{p}");
            d.objects.push(boxed(name.clone(), "wall", center, half));
            // A wall belongs to the rooms on both its sides.
            for &(i, j) in &w.cells {
                // Cells were pushed row by row.
                d.cells[index(i, j)].objects.push(name.clone());
            }
        }
    }
    d.camera = corridor_camera(o);
    d
}

/// From the first room of the corridor row, looking down its chain of centred doors.
pub fn corridor_camera(o: &BuildingOptions) -> CameraDesc {
    let z = (o.rooms[1] / 2) as f64 * ROOM + ROOM / 2.0;
    CameraDesc { eye: [0.6, 1.5, z + 0.2], target: [o.rooms[0] as f64 * ROOM, 1.2, z], near: 0.05, fov_y: 60.0, ..CameraDesc::default() }
}

/// Cameras all over the building: `n` at random in rooms (at least 0.4 from every wall, so
/// that no near plane cuts one), the corridor's, and cameras standing in doorways, looking
/// along the wall and through the door at an angle.
pub fn cameras(o: &BuildingOptions, desc: &SceneDesc, n: usize, seed: u64) -> Vec<CameraDesc> {
    let mut rng = Rng(seed);
    let [nx, nz] = o.rooms;
    let mut out = vec![corridor_camera(o)];
    for _ in 0..n {
        let (i, j) = ((rng.next() * nx as f64) as usize, (rng.next() * nz as f64) as usize);
        let m = WALL / 2.0 + 0.4;
        let eye = [
            rng.range(i as f64 * ROOM + m, (i + 1) as f64 * ROOM - m),
            rng.range(0.3, 2.6),
            rng.range(j as f64 * ROOM + m, (j + 1) as f64 * ROOM - m),
        ];
        let yaw = rng.range(0.0, std::f64::consts::TAU);
        let pitch = rng.range(-0.35, 0.25);
        let target = [eye[0] + yaw.cos() * pitch.cos(), eye[1] + pitch.sin(), eye[2] + yaw.sin() * pitch.cos()];
        out.push(CameraDesc { eye, target, near: 0.05, fov_y: 60.0, ..CameraDesc::default() });
    }
    for p in desc.portals.iter().take(3) {
        let c: [f64; 3] = std::array::from_fn(|k| p.points.iter().map(|q| q[k]).sum::<f64>() / p.points.len() as f64);
        let eye = [c[0], 1.5, c[2]];
        let along = [p.points[1][0] - p.points[0][0], 0.0, p.points[1][2] - p.points[0][2]];
        let across = [along[2], 0.0, -along[0]];
        for dir in
            [along, [along[0] + across[0], 0.0, along[2] + across[2]], [across[0] - 0.3 * along[0], -0.1, across[2] - 0.3 * along[2]]]
        {
            let target = [eye[0] + dir[0], eye[1] + dir[1], eye[2] + dir[2]];
            out.push(CameraDesc { eye, target, near: 0.05, fov_y: 60.0, ..CameraDesc::default() });
        }
    }
    out
}

//! `ashlar-peer-wgpu DIR FRAMES [NAME...]`: draws the benchmark scenes that Ashlar's scene
//! bench exported into DIR (`NAME.json`, `NAME.vertices`, `NAME.indices`, and Ashlar's own
//! pixels `NAME.ashlar.rgba`) with wgpu on the same Vulkan driver, FRAMES frames each with
//! readback, and prints the median and min frame and how many pixels differ from Ashlar's.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use serde::Deserialize;

/// Written by `benches/peer_ash.rs` (`PeerScene::export`).
#[derive(Deserialize)]
struct Exported {
    width: u32,
    height: u32,
    samples: u32,
    reverse_z: bool,
    background: [f32; 4],
    blinn: bool,
    double_sided: bool,
    /// view_proj, light_dir, light_color, ambient, eye: 32 floats.
    frame: Vec<f32>,
    draws: Vec<ExportedDraw>,
    /// The OBJ file of each draw, when every mesh came from one: loaded here with tobj.
    #[serde(default)]
    objs: Option<Vec<String>>,
}

#[derive(Deserialize)]
struct ExportedDraw {
    first_index: u32,
    index_count: u32,
    vertex_offset: i32,
    /// model (16 floats), colour (4), specular (4).
    object: Vec<f32>,
}

/// A draw's (first index, index count, vertex offset).
type Range = (u32, u32, i32);

/// Every distinct OBJ file once, in one vertex (position, normal) and one index list; the
/// (first index, index count, vertex offset) of each draw.
fn load_objs(objs: &[String]) -> (Vec<f32>, Vec<u32>, Vec<Range>) {
    let (mut vertices, mut indices, mut ranges) = (Vec::new(), Vec::new(), Vec::new());
    let mut seen = std::collections::HashMap::new();
    let options = tobj::LoadOptions { single_index: true, triangulate: true, ..Default::default() };
    for path in objs {
        let range = *seen.entry(path.clone()).or_insert_with(|| {
            let (models, _) = tobj::load_obj(path, &options).unwrap_or_else(|e| panic!("{path}: {e}"));
            let (first, base) = (indices.len() as u32, (vertices.len() / 6) as i32);
            for m in &models {
                let mesh = &m.mesh;
                let offset = (vertices.len() / 6 - base as usize) as u32;
                for (p, n) in mesh.positions.chunks(3).zip(mesh.normals.chunks(3)) {
                    vertices.extend_from_slice(p);
                    vertices.extend_from_slice(n);
                }
                indices.extend(mesh.indices.iter().map(|i| i + offset));
            }
            (first, indices.len() as u32 - first, base)
        });
        ranges.push(range);
    }
    (vertices, indices, ranges)
}

struct Peer {
    device: wgpu::Device,
    queue: wgpu::Queue,
    pipeline: wgpu::RenderPipeline,
    bind_group: wgpu::BindGroup,
    vertices: wgpu::Buffer,
    indices: wgpu::Buffer,
    color: wgpu::TextureView,
    resolve: Option<wgpu::TextureView>,
    resolved: wgpu::Texture,
    depth: wgpu::TextureView,
    readback: wgpu::Buffer,
    scene: Exported,
    /// From the scene file to a pipeline ready to draw, on a device already made.
    startup: Duration,
}

fn read(path: &Path) -> Vec<u8> {
    std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

impl Peer {
    fn new(dir: &Path, name: &str) -> Peer {
        use wgpu::util::DeviceExt;
        let scene: Exported = serde_json::from_slice(&read(&dir.join(format!("{name}.json")))).expect("scene JSON");
        let instance = wgpu::Instance::new(&wgpu::InstanceDescriptor { backends: wgpu::Backends::VULKAN, ..Default::default() });
        let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions::default())).expect("a Vulkan adapter");
        let (device, queue) =
            pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor { required_limits: adapter.limits(), ..Default::default() }))
                .expect("a device");
        let t = Instant::now();
        let mut scene = scene;
        let (vertex_bytes, index_bytes) = match &scene.objs {
            Some(objs) => {
                let (v, i, ranges) = load_objs(objs);
                for (d, (first, count, base)) in scene.draws.iter_mut().zip(ranges) {
                    (d.first_index, d.index_count, d.vertex_offset) = (first, count, base);
                }
                (bytemuck::cast_slice(&v).to_vec(), bytemuck::cast_slice(&i).to_vec())
            }
            None => (read(&dir.join(format!("{name}.vertices"))), read(&dir.join(format!("{name}.indices")))),
        };
        let vertices = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("vertices"),
            contents: &vertex_bytes,
            usage: wgpu::BufferUsages::VERTEX,
        });
        let indices = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("indices"),
            contents: &index_bytes,
            usage: wgpu::BufferUsages::INDEX,
        });
        let frame = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("frame"),
            contents: bytemuck::cast_slice(&scene.frame),
            usage: wgpu::BufferUsages::UNIFORM,
        });
        let objects: Vec<f32> = scene.draws.iter().flat_map(|d| d.object.iter().copied()).collect();
        let objects = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("objects"),
            contents: bytemuck::cast_slice(&objects),
            usage: wgpu::BufferUsages::STORAGE,
        });
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("shader"),
            source: wgpu::ShaderSource::Wgsl(include_str!("shader.wgsl").into()),
        });
        let format = wgpu::TextureFormat::Rgba8UnormSrgb;
        let compare = if scene.reverse_z { wgpu::CompareFunction::Greater } else { wgpu::CompareFunction::Less };
        let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("scene"),
            layout: None,
            vertex: wgpu::VertexState {
                module: &module,
                entry_point: Some("vs_main"),
                compilation_options: Default::default(),
                buffers: &[wgpu::VertexBufferLayout {
                    array_stride: 24,
                    step_mode: wgpu::VertexStepMode::Vertex,
                    attributes: &wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3],
                }],
            },
            primitive: wgpu::PrimitiveState {
                cull_mode: if scene.double_sided { None } else { Some(wgpu::Face::Back) },
                ..Default::default()
            },
            depth_stencil: Some(wgpu::DepthStencilState {
                format: wgpu::TextureFormat::Depth32Float,
                depth_write_enabled: true,
                depth_compare: compare,
                stencil: Default::default(),
                bias: Default::default(),
            }),
            multisample: wgpu::MultisampleState { count: scene.samples, ..Default::default() },
            fragment: Some(wgpu::FragmentState {
                module: &module,
                entry_point: Some(if scene.blinn { "fs_blinn" } else { "fs_lambert" }),
                compilation_options: Default::default(),
                targets: &[Some(wgpu::ColorTargetState { format, blend: None, write_mask: wgpu::ColorWrites::ALL })],
            }),
            multiview_mask: None,
            cache: None,
        });
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("scene"),
            layout: &pipeline.get_bind_group_layout(0),
            entries: &[
                wgpu::BindGroupEntry { binding: 0, resource: frame.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 1, resource: objects.as_entire_binding() },
            ],
        });
        let size = wgpu::Extent3d { width: scene.width, height: scene.height, depth_or_array_layers: 1 };
        let texture = |samples: u32, format, usage| {
            device.create_texture(&wgpu::TextureDescriptor {
                label: None,
                size,
                mip_level_count: 1,
                sample_count: samples,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage,
                view_formats: &[],
            })
        };
        let attach = wgpu::TextureUsages::RENDER_ATTACHMENT;
        let color_tex = texture(scene.samples, format, attach | wgpu::TextureUsages::COPY_SRC);
        let resolved = if scene.samples > 1 { texture(1, format, attach | wgpu::TextureUsages::COPY_SRC) } else { color_tex.clone() };
        let resolve = (scene.samples > 1).then(|| resolved.create_view(&Default::default()));
        let depth = texture(scene.samples, wgpu::TextureFormat::Depth32Float, attach).create_view(&Default::default());
        let readback = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("readback"),
            size: scene.width as u64 * scene.height as u64 * 4,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        Peer {
            color: color_tex.create_view(&Default::default()),
            device,
            queue,
            pipeline,
            bind_group,
            vertices,
            indices,
            resolve,
            resolved,
            depth,
            readback,
            scene,
            startup: t.elapsed(),
        }
    }

    /// One frame: encode every draw, submit, map the readback buffer, copy out.
    fn frame(&self, out: &mut [u8]) {
        let s = &self.scene;
        let mut encoder = self.device.create_command_encoder(&Default::default());
        {
            let bg = s.background.map(f64::from);
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("scene"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &self.color,
                    depth_slice: None,
                    resolve_target: self.resolve.as_ref(),
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color { r: bg[0], g: bg[1], b: bg[2], a: bg[3] }),
                        store: if self.resolve.is_some() { wgpu::StoreOp::Discard } else { wgpu::StoreOp::Store },
                    },
                })],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &self.depth,
                    depth_ops: Some(wgpu::Operations {
                        load: wgpu::LoadOp::Clear(if s.reverse_z { 0.0 } else { 1.0 }),
                        store: wgpu::StoreOp::Discard,
                    }),
                    stencil_ops: None,
                }),
                ..Default::default()
            });
            pass.set_pipeline(&self.pipeline);
            pass.set_bind_group(0, &self.bind_group, &[]);
            pass.set_vertex_buffer(0, self.vertices.slice(..));
            pass.set_index_buffer(self.indices.slice(..), wgpu::IndexFormat::Uint32);
            for (i, d) in s.draws.iter().enumerate() {
                let i = i as u32;
                pass.draw_indexed(d.first_index..d.first_index + d.index_count, d.vertex_offset, i..i + 1);
            }
        }
        encoder.copy_texture_to_buffer(
            self.resolved.as_image_copy(),
            wgpu::TexelCopyBufferInfo {
                buffer: &self.readback,
                layout: wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(s.width * 4), rows_per_image: Some(s.height) },
            },
            wgpu::Extent3d { width: s.width, height: s.height, depth_or_array_layers: 1 },
        );
        self.queue.submit([encoder.finish()]);
        let slice = self.readback.slice(..);
        slice.map_async(wgpu::MapMode::Read, |r| r.expect("map the readback buffer"));
        self.device.poll(wgpu::PollType::wait_indefinitely()).expect("poll");
        out.copy_from_slice(&slice.get_mapped_range());
        self.readback.unmap();
    }
}

fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let dir = PathBuf::from(args.get(1).expect("usage: ashlar-peer-wgpu DIR FRAMES [NAME...]"));
    let frames: usize = args.get(2).and_then(|f| f.parse().ok()).unwrap_or(10).max(3);
    let mut names: Vec<String> = args[3..].to_vec();
    if names.is_empty() {
        let mut found: Vec<String> = std::fs::read_dir(&dir)
            .expect("the export folder")
            .filter_map(|e| e.ok()?.file_name().to_str()?.strip_suffix(".json").map(String::from))
            .collect();
        found.sort();
        names = found;
    }
    for name in names {
        let peer = Peer::new(&dir, &name);
        let startup = peer.startup;
        let mut pixels = vec![0u8; (peer.scene.width * peer.scene.height * 4) as usize];
        peer.frame(&mut pixels); // warm-up: pipelines compile on first use
        let mut times: Vec<Duration> = (0..frames)
            .map(|_| {
                let t = Instant::now();
                peer.frame(&mut pixels);
                t.elapsed()
            })
            .collect();
        times.sort();
        std::fs::write(dir.join(format!("{name}.wgpu.rgba")), &pixels).expect("write the wgpu picture");
        let ashlar = std::fs::read(dir.join(format!("{name}.ashlar.rgba"))).unwrap_or_default();
        let differ = if ashlar.len() == pixels.len() {
            let n = ashlar.chunks(4).zip(pixels.chunks(4)).filter(|(a, b)| (0..3).any(|c| a[c].abs_diff(b[c]) > 8)).count();
            format!("{:.2}%", 100.0 * n as f64 / (pixels.len() / 4) as f64)
        } else {
            "(no Ashlar picture)".into()
        };
        println!(
            "wgpu {name}: median {:.2} ms, min {:.2} ms, {frames} frames; start-up ({}upload, pipeline) {:.1} ms; pixels differing from Ashlar's by more than 8 levels: {differ}",
            ms(times[times.len() / 2]),
            ms(times[0]),
            if peer.scene.objs.is_some() { "OBJ files with tobj, " } else { "exported geometry, " },
            ms(startup)
        );
        if peer.scene.objs.is_some() {
            println!("wgpu-startup {name} {:.3}", ms(startup));
        }
    }
}

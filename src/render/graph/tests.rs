//! The frame graph's rules, checked without a device: the order, the culling and the
//! barriers the graph derives.

use super::*;
use ash::vk::Handle;
use vk::AccessFlags2 as A;
use vk::PipelineStageFlags2 as S;

use super::record::Schedule;
use crate::gpu::barrier::{BufferAccess, ImageAccess, Shaders};

fn image(g: &mut GraphBuilder<&'static str>, name: &str, raw: u64) -> ImageHandle {
    g.import_image(name, vk::Image::from_raw(raw), vk::ImageSubresourceRange::default())
}

/// The dependencies of one recording, computed without a device: (pass, dependency).
fn dependencies(g: &mut Graph<&'static str>, slot: usize) -> Vec<(String, Dependency)> {
    let Schedule { deps, last, states, scopes } = g.schedule(slot);
    (g.states, g.scopes) = (states, scopes);
    let mut out: Vec<(String, Dependency)> = deps.iter().map(|(i, d)| (g.nodes[*i].name.clone(), *d)).collect();
    out.extend(last.into_iter().map(|d| ("(host)".to_string(), d)));
    out
}

#[test]
fn passes_whose_results_nothing_reads_are_left_out() {
    let mut g = GraphBuilder::new();
    let shadow = image(&mut g, "shadow map", 1);
    let unused = image(&mut g, "debug view", 2);
    let color = image(&mut g, "color", 3);
    let out = g.import_buffer("readback", vk::Buffer::from_raw(4));
    g.output(out);
    g.pass("shadow", "shadow", |p| {
        p.image_discarding(shadow, ImageAccess::Depth);
    });
    g.pass("debug", "debug", |p| {
        p.image(unused, ImageAccess::Storage(Shaders::Compute));
    });
    g.pass("forward", "forward", |p| {
        p.image(shadow, ImageAccess::Sampled(Shaders::Fragment)).image_discarding(color, ImageAccess::Color);
    });
    g.pass("copy", "copy", |p| {
        p.image(color, ImageAccess::TransferSrc).buffer(out, BufferAccess::TransferDst);
    });
    let g = g.compile().unwrap();
    assert_eq!(g.passes().copied().collect::<Vec<_>>(), ["shadow", "forward", "copy"]);
    assert_eq!(g.describe().last().unwrap(), "(left out, nothing reads its results) debug");
}

#[test]
fn a_pass_whose_image_is_overwritten_whole_is_left_out() {
    let mut g = GraphBuilder::new();
    let img = image(&mut g, "image", 1);
    let out = g.import_buffer("readback", vk::Buffer::from_raw(2));
    g.output(out);
    for name in ["first", "second"] {
        g.pass(name, name, |p| {
            p.image_discarding(img, ImageAccess::TransferDst);
        });
    }
    g.pass("copy", "copy", |p| {
        p.image(img, ImageAccess::TransferSrc).buffer(out, BufferAccess::TransferDst);
    });
    let g = g.compile().unwrap();
    assert_eq!(g.passes().copied().collect::<Vec<_>>(), ["second", "copy"]);
}

#[test]
fn a_reader_declared_before_its_writer_goes_after_it() {
    let mut g = GraphBuilder::new();
    let data = g.import_buffer("data", vk::Buffer::from_raw(1));
    let out = g.import_buffer("out", vk::Buffer::from_raw(2));
    g.output(out);
    g.pass("use", "use", |p| {
        p.buffer(data, BufferAccess::StorageRead(Shaders::Compute)).buffer(out, BufferAccess::StorageWrite(Shaders::Compute));
    });
    g.pass("make", "make", |p| {
        p.buffer(data, BufferAccess::StorageWrite(Shaders::Compute));
    });
    let g = g.compile().unwrap();
    assert_eq!(g.passes().copied().collect::<Vec<_>>(), ["make", "use"]);
}

#[test]
fn barriers_follow_from_the_declared_uses() {
    let mut g = GraphBuilder::new();
    let shadow = image(&mut g, "shadow map", 1);
    let color = image(&mut g, "color", 2);
    let uniforms = g.import_buffer("uniforms", vk::Buffer::from_raw(3));
    let staging = g.import_host_buffer("uniforms (host copy)", &[vk::Buffer::from_raw(4), vk::Buffer::from_raw(5)]);
    let out = g.import_buffer("readback", vk::Buffer::from_raw(6));
    g.output(out);
    g.pass("upload", "upload", |p| {
        p.buffer(staging, BufferAccess::TransferSrc).buffer(uniforms, BufferAccess::TransferDst);
    });
    g.pass("shadow", "shadow", |p| {
        p.buffer(uniforms, BufferAccess::Uniform(Shaders::Vertex)).image_discarding(shadow, ImageAccess::Depth);
    });
    g.pass("opaque", "opaque", |p| {
        p.in_target()
            .buffer(uniforms, BufferAccess::Uniform(Shaders::Graphics))
            .image(shadow, ImageAccess::Sampled(Shaders::Fragment))
            .image_discarding(color, ImageAccess::Color);
    });
    g.pass("blended", "blended", |p| {
        p.in_target().buffer(uniforms, BufferAccess::Uniform(Shaders::Graphics)).image(color, ImageAccess::Color);
    });
    g.pass("copy", "copy", |p| {
        p.image(color, ImageAccess::TransferSrc).buffer(out, BufferAccess::TransferDst);
    });
    let mut g = g.compile().unwrap();
    let first = dependencies(&mut g, 0);
    let names: Vec<(&str, &str)> = first.iter().map(|(p, d)| (p.as_str(), g.resources[d.resource].name.as_str())).collect();
    // Frame 1: the upload's copy is waited for by the shadow pass's vertex shader, then
    // again by the forward pass's other stages; the map goes from depth to sampled; the
    // colour is cleared from nothing; the second pass in the target needs no barrier.
    assert_eq!(
        names,
        [
            ("shadow", "uniforms"),
            ("shadow", "shadow map"),
            ("opaque", "uniforms"),
            ("opaque", "shadow map"),
            ("opaque", "color"),
            ("copy", "color"),
            ("(host)", "readback"),
        ]
    );
    let d = |k: usize| first[k].1;
    assert_eq!(d(0).src, (S::ALL_TRANSFER, A::TRANSFER_WRITE));
    assert_eq!(d(0).dst, (S::VERTEX_SHADER, A::UNIFORM_READ));
    assert_eq!(d(1).layouts, (vk::ImageLayout::UNDEFINED, vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL));
    assert_eq!(d(3).src.1, A::DEPTH_STENCIL_ATTACHMENT_WRITE, "only writes are made available");
    assert_eq!(d(3).layouts, (vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL, vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL));
    assert_eq!(d(5).src, (S::COLOR_ATTACHMENT_OUTPUT, A::COLOR_ATTACHMENT_WRITE));
    // Frame 2: the upload waits for frame 1's reads of the uniforms (write after read),
    // and the shadow pass for frame 1's sampling of the map.
    let second = dependencies(&mut g, 1);
    let upload = second.iter().find(|(p, _)| p == "upload").expect("a barrier before the upload").1;
    assert_eq!(g.resources[upload.resource].name, "uniforms");
    assert!(upload.src.0.contains(S::VERTEX_SHADER | S::FRAGMENT_SHADER | S::ALL_TRANSFER), "{:?}", upload.src);
    assert_eq!(upload.src.1, A::TRANSFER_WRITE, "reads need no making available, last frame's copy does");
    let shadow = second.iter().find(|(p, d)| p == "shadow" && g.resources[d.resource].name == "shadow map").unwrap().1;
    assert_eq!(shadow.src.0, S::FRAGMENT_SHADER);
    assert_eq!(shadow.layouts.0, vk::ImageLayout::UNDEFINED, "a discarded map is not kept");
}

#[test]
fn each_frame_waits_for_the_last_frames_attachment_writes() {
    let mut g = GraphBuilder::new();
    let depth = image(&mut g, "depth", 1);
    let color = image(&mut g, "color", 2);
    let out = g.import_buffer("readback", vk::Buffer::from_raw(3));
    g.output(out);
    g.pass("draw", "draw", |p| {
        p.in_target().image_discarding(depth, ImageAccess::Depth).image_discarding(color, ImageAccess::Color);
    });
    g.pass("more", "more", |p| {
        p.in_target().image(depth, ImageAccess::Depth).image(color, ImageAccess::Color);
    });
    g.pass("copy", "copy", |p| {
        p.image(color, ImageAccess::TransferSrc).buffer(out, BufferAccess::TransferDst);
    });
    let mut g = g.compile().unwrap();
    dependencies(&mut g, 0);
    // Depth stays in its attachment layout between frames; the second frame's clear
    // must still wait for the first frame's depth writes.
    let second = dependencies(&mut g, 0);
    let d = second.iter().find(|(p, d)| p == "draw" && g.resources[d.resource].name == "depth").expect("a barrier on depth").1;
    assert!(d.src.1.contains(A::DEPTH_STENCIL_ATTACHMENT_WRITE), "{:?}", d.src);
    assert_eq!(d.layouts.0, vk::ImageLayout::UNDEFINED);
    assert!(!second.iter().any(|(p, _)| p == "more"), "inside the scope, no barrier: {second:?}");
}

#[test]
fn a_write_is_made_visible_even_to_its_own_stage() {
    let mut g = GraphBuilder::new();
    let state = g.import_buffer("state", vk::Buffer::from_raw(1));
    let order = g.import_buffer("order", vk::Buffer::from_raw(2));
    g.output(order);
    g.pass("simulate", "simulate", |p| {
        p.buffer(state, BufferAccess::Storage(Shaders::Compute));
    });
    g.pass("sort", "sort", |p| {
        p.buffer(state, BufferAccess::StorageRead(Shaders::Compute)).buffer(order, BufferAccess::StorageWrite(Shaders::Compute));
    });
    let mut g = g.compile().unwrap();
    let deps = dependencies(&mut g, 0);
    let d = deps.iter().find(|(p, _)| p == "sort").expect("the sort waits for the simulation").1;
    assert_eq!((d.src, d.dst), ((S::COMPUTE_SHADER, A::SHADER_STORAGE_WRITE), (S::COMPUTE_SHADER, A::SHADER_STORAGE_READ)));
}

#[test]
fn a_dependency_inside_the_rendering_scope_is_refused() {
    let mut g = GraphBuilder::new();
    let color = image(&mut g, "color", 1);
    let data = g.import_buffer("data", vk::Buffer::from_raw(2));
    g.pass("write", "write", |p| {
        p.in_target().side_effect().image_discarding(color, ImageAccess::Color).buffer(data, BufferAccess::StorageWrite(Shaders::Fragment));
    });
    g.pass("read", "read", |p| {
        p.in_target().side_effect().image(color, ImageAccess::Color).buffer(data, BufferAccess::StorageRead(Shaders::Vertex));
    });
    let e = g.compile().err().expect("refused").to_string();
    assert!(e.contains("data") && e.contains("rendering scope"), "{e}");
}

#[test]
fn a_host_written_resource_needs_a_version_for_every_slot() {
    let mut g = GraphBuilder::<&'static str>::new();
    let staging = g.import_host_buffer("lines", &[vk::Buffer::from_raw(1)]);
    let out = g.import_buffer("out", vk::Buffer::from_raw(2));
    g.output(out);
    g.pass("copy", "copy", |p| {
        p.buffer(staging, BufferAccess::TransferSrc).buffer(out, BufferAccess::TransferDst);
    });
    let g = g.compile().unwrap();
    assert!(g.check_slot(0).is_ok());
    let e = g.check_slot(1).expect_err("slot 1 has no version").to_string();
    assert!(e.contains("lines") && e.contains("frame slot 1"), "{e}");
}

#[test]
fn an_image_in_two_layouts_in_one_pass_is_refused() {
    let mut g = GraphBuilder::new();
    let img = image(&mut g, "map", 1);
    g.pass("bad", "bad", |p| {
        p.side_effect().image(img, ImageAccess::Sampled(Shaders::Fragment)).image(img, ImageAccess::TransferDst);
    });
    let e = g.compile().err().expect("refused").to_string();
    assert!(e.contains("bad") && e.contains("two layouts"), "{e}");
}

#[test]
fn a_split_pass_in_the_target_is_refused() {
    let mut g = GraphBuilder::new();
    let color = image(&mut g, "color", 1);
    g.pass("draw", "draw", |p| {
        p.in_target().split().image(color, ImageAccess::Color);
    });
    let err = g.compile().err().expect("refused");
    assert!(err.to_string().contains("draw") && err.to_string().contains("rendering scope"), "{err}");
}

/// Transients that no pass uses at the same time share bytes, and the second's first write
/// waits for the first's last read (and, a frame later, the first's for the second's).
#[test]
fn transients_that_never_meet_share_bytes_and_wait_for_each_other() {
    let mut g = GraphBuilder::new();
    let usage = vk::BufferUsageFlags::TRANSFER_SRC | vk::BufferUsageFlags::TRANSFER_DST;
    let (first, second) = (g.transient_buffer("first", 64, usage), g.transient_buffer("second", 64, usage));
    let (a, b) = (g.import_buffer("out a", vk::Buffer::from_raw(1)), g.import_buffer("out b", vk::Buffer::from_raw(2)));
    g.output(a);
    g.output(b);
    // a is filled by a transfer, b written by a compute shader: who waits for whom shows.
    for (t, out, n, fill) in [(first, a, "a", BufferAccess::TransferDst), (second, b, "b", BufferAccess::StorageWrite(Shaders::Compute))] {
        g.pass(n, format!("fill {n}"), |p| {
            p.buffer(t, fill);
        });
        g.pass(n, format!("copy {n}"), |p| {
            p.buffer(t, BufferAccess::TransferSrc).buffer(out, BufferAccess::TransferDst);
        });
    }
    let mut g = g.compile().unwrap();
    assert!(g.check_slot(0).unwrap_err().to_string().contains("Graph::allocate"));
    g.lay_out_without_memory();
    assert!(g.describe().iter().any(|l| l == "(transient) second: 64 bytes at 0, sharing bytes with first"), "{:?}", g.describe());
    let waits = |deps: &[(String, Dependency)], pass: &str| {
        let d = deps.iter().find(|(p, d)| p == pass && d.memory).map(|(_, d)| *d);
        d.unwrap_or_else(|| panic!("no barrier on all memory before {pass}: {deps:?}")).src
    };
    let frame = dependencies(&mut g, 0);
    // fill a wrote the bytes and copy a read them: fill b waits for both, as any write after
    // a write and a read of one resource does.
    assert_eq!(waits(&frame, "fill b"), (S::ALL_TRANSFER, A::TRANSFER_WRITE));
    assert!(!frame.iter().any(|(p, _)| p == "fill a"), "nothing came before the first frame's first fill");
    // Last frame b was written by a compute shader and read by a copy: fill a waits for
    // those (its own last uses were transfers only).
    let next = dependencies(&mut g, 0);
    assert_eq!(waits(&next, "fill a"), (S::ALL_TRANSFER | S::COMPUTE_SHADER, A::TRANSFER_WRITE | A::SHADER_STORAGE_WRITE));
    // Alive together, they do not share: no wait between the fills.
    let mut h = GraphBuilder::new();
    let (first, second) = (h.transient_buffer("first", 64, usage), h.transient_buffer("second", 64, usage));
    let out = h.import_buffer("out", vk::Buffer::from_raw(1));
    h.output(out);
    h.pass("fill", "fill", |p| {
        p.buffer(first, BufferAccess::TransferDst).buffer(second, BufferAccess::TransferDst);
    });
    h.pass("copy", "copy", |p| {
        p.buffer(first, BufferAccess::TransferSrc).buffer(second, BufferAccess::TransferSrc).buffer(out, BufferAccess::TransferDst);
    });
    let mut h = h.compile().unwrap();
    h.lay_out_without_memory();
    assert_eq!(h.transient_memory().0, 128);
    assert!(h.describe().iter().any(|l| l == "(transient) second: 64 bytes at 64"), "{:?}", h.describe());
}

/// Passes in the target's rendering scope get their barriers before it begins: transients
/// used by two of them are alive through the whole scope, so they never share bytes.
#[test]
fn transients_in_one_rendering_scope_never_share_bytes() {
    let mut g = GraphBuilder::new();
    let usage = vk::BufferUsageFlags::STORAGE_BUFFER;
    let (first, second) = (g.transient_buffer("first", 64, usage), g.transient_buffer("second", 64, usage));
    let color = image(&mut g, "color", 1);
    let out = g.import_buffer("out", vk::Buffer::from_raw(2));
    g.output(out);
    for (n, t) in [("draw 1", first), ("draw 2", second)] {
        g.pass(n, n, |p| {
            p.in_target().image(color, ImageAccess::Color).buffer(t, BufferAccess::StorageWrite(Shaders::Fragment));
        });
    }
    g.pass("copy", "copy", |p| {
        p.image(color, ImageAccess::TransferSrc).buffer(out, BufferAccess::TransferDst);
    });
    let mut g = g.compile().unwrap();
    g.lay_out_without_memory();
    assert!(g.describe().iter().any(|l| l == "(transient) second: 64 bytes at 64"), "{:?}", g.describe());
}

/// Transient images that never meet share bytes of the images' block (apart from the
/// buffers'), and the second's first use starts it from UNDEFINED, waiting on all memory
/// for the first's last uses; an image whose first use keeps its texels is refused.
#[test]
fn transient_images_that_never_meet_share_bytes_and_start_undefined() {
    use crate::gpu::{ColorFormat, ImageDesc};
    let desc = ImageDesc::color(8, 8, ColorFormat::Rgba8Unorm).usage(vk::ImageUsageFlags::TRANSFER_SRC | vk::ImageUsageFlags::TRANSFER_DST);
    let mut g = GraphBuilder::new();
    let (first, second) = (g.transient_image("first", desc), g.transient_image("second", desc));
    let usage = vk::BufferUsageFlags::TRANSFER_SRC | vk::BufferUsageFlags::TRANSFER_DST;
    let scratch = g.transient_buffer("scratch", 256, usage);
    let out = g.import_buffer("out", vk::Buffer::from_raw(1));
    g.output(out);
    for (t, n) in [(first, "a"), (second, "b")] {
        g.pass(n, format!("clear {n}"), |p| {
            p.image_discarding(t, ImageAccess::TransferDst);
        });
        g.pass(n, format!("copy {n}"), |p| {
            p.image(t, ImageAccess::TransferSrc).buffer(out, BufferAccess::TransferDst);
        });
    }
    g.pass("scratch", "scratch", |p| {
        p.buffer(scratch, BufferAccess::TransferDst).buffer(out, BufferAccess::TransferDst);
    });
    let mut g = g.compile().unwrap();
    g.lay_out_without_memory();
    let lines = g.describe();
    assert!(lines.iter().any(|l| l == "(transient) second: 256 bytes at 0 of the images' block, sharing bytes with first"), "{lines:?}");
    assert!(lines.iter().any(|l| l == "(transient) scratch: 256 bytes at 0"), "the buffer shares with no image: {lines:?}");
    let frame = dependencies(&mut g, 0);
    let clear_b = frame.iter().find(|(p, d)| p == "clear b" && d.resource == second.0).map(|(_, d)| *d).expect("a barrier before clear b");
    assert!(clear_b.memory, "on all memory: {clear_b:?}");
    assert_eq!(clear_b.layouts, (vk::ImageLayout::UNDEFINED, vk::ImageLayout::TRANSFER_DST_OPTIMAL));
    // The copy of a read it last (after the transition that made the clear's write visible):
    // b's clear waits for that transfer stage; nothing of a's is left to make available.
    assert_eq!(clear_b.src, (S::ALL_TRANSFER, A::NONE), "{clear_b:?}");

    let mut h = GraphBuilder::new();
    let t = h.transient_image("kept", desc);
    let out = h.import_buffer("out", vk::Buffer::from_raw(1));
    h.output(out);
    h.pass("draw", "draw over", |p| {
        p.image(t, ImageAccess::TransferDst);
    });
    h.pass("copy", "copy", |p| {
        p.image(t, ImageAccess::TransferSrc).buffer(out, BufferAccess::TransferDst);
    });
    let e = h.compile().err().expect("refused");
    assert!(e.to_string().contains("kept") && e.to_string().contains("not overwritten whole by draw over"), "{e}");
}

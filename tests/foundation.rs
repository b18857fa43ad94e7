//! The Vulkan core on the real device with validation on: ownership and drop order,
//! validation that really counts, device limits, and every bad-input error.

mod common;

use ash::vk;
use ashlar::demo::{Cube, CubeOptions, TexturedQuad, Triangle};
use ashlar::gpu::shader::{self, Binding, Shader};
use ashlar::gpu::{Buffer, BufferDesc, BufferMemory, CullMode, DepthTest, GraphicsDesc, Pipeline};
use ashlar::render::{Renderer, TargetDesc};
use ashlar::{Context, ContextOptions, Error};
use common::{assert_no_validation_errors, context, finish};

#[test]
fn validation_counts_errors_and_reports_leaks() {
    // A sampler created behind Ashlar's back and never destroyed: the layer must report it
    // when the device is destroyed. This shows `finish` would catch a real leak.
    let ctx = context();
    let report = ctx.report();
    let info = vk::SamplerCreateInfo::default();
    // SAFETY: a valid create info on a live device; leaking the handle is the point.
    let _leaked = unsafe { ctx.device().raw().create_sampler(&info, None) }.unwrap();
    assert_eq!(report.errors(), 0);
    drop(ctx);
    assert!(report.errors() > 0, "the leaked sampler must be reported");
    let text = report.messages().join("\n");
    assert!(text.contains("VkSampler"), "the report should name the leaked object: {text}");
}

#[test]
fn synchronization_validation_catches_a_missing_barrier() {
    // A fill, then a copy from the filled buffer with no barrier between: a read-after-write
    // hazard that only synchronization validation sees. This shows the tests would catch a
    // barrier missing from a pass.
    let ctx = context();
    let report = ctx.report();
    let usage = vk::BufferUsageFlags::TRANSFER_SRC | vk::BufferUsageFlags::TRANSFER_DST;
    let desc = BufferDesc { size: 1024, usage, memory: BufferMemory::Device };
    let (a, b) = (Buffer::new(ctx.device(), desc, "hazard a").unwrap(), Buffer::new(ctx.device(), desc, "hazard b").unwrap());
    let mut cmds = ashlar::gpu::Commands::new(ctx.device(), "hazard").unwrap();
    cmds.run(|dev, cmd| {
        // SAFETY: both buffers are live and have the transfer usages; the hazard is the point.
        unsafe {
            dev.cmd_fill_buffer(cmd, a.handle(), 0, vk::WHOLE_SIZE, 7);
            dev.cmd_copy_buffer(cmd, a.handle(), b.handle(), &[vk::BufferCopy { src_offset: 0, dst_offset: 0, size: 1024 }]);
        }
        Ok(())
    })
    .unwrap();
    let text = report.messages().join("\n");
    assert!(report.errors() > 0 && text.contains("SYNC-HAZARD-READ-AFTER-WRITE"), "the hazard must be reported: {text}");
    drop((cmds, a, b));
    drop(ctx);
}

#[test]
fn render_drop_everything_leaks_nothing() {
    let ctx = context();
    let desc = TargetDesc::new(64, 48).samples(4);
    let mut renderer = Renderer::new(&ctx, desc).unwrap();
    let cube = Cube::new(&ctx, &desc, CubeOptions::default()).unwrap();
    let quad = TexturedQuad::new(&ctx, &desc).unwrap();
    let tri = Triangle::new(&ctx, &desc).unwrap();
    renderer.render(&[&quad, &cube, &tri]).unwrap();
    let report = ctx.report();
    // Resources hold the device: dropping the context first must still be safe, and the
    // device must go only with the last resource.
    drop(ctx);
    drop((tri, quad, cube, renderer));
    assert_no_validation_errors(&report);
}

#[test]
fn resources_outlive_the_context_handle() {
    let ctx = context();
    let report = ctx.report();
    let desc = BufferDesc { size: 256, usage: vk::BufferUsageFlags::UNIFORM_BUFFER, memory: BufferMemory::Upload };
    let mut buffer = Buffer::new(ctx.device(), desc, "outliving buffer").unwrap();
    drop(ctx);
    buffer.write(&[7u8; 256]).unwrap();
    assert_eq!(buffer.mapped().unwrap()[255], 7);
    let err = buffer.write(&[0u8; 257]).unwrap_err().to_string();
    assert!(err.contains("257 bytes do not fit in 256"), "{err}");
    drop(buffer);
    assert_no_validation_errors(&report);
}

#[test]
fn device_reports_the_limits_that_matter() {
    let ctx = context();
    let info = ctx.info().clone();
    assert!(info.msaa_counts.contains(&1) && info.max_image_dimension_2d >= 4096, "{info:?}");
    assert!(info.api_version.starts_with("1.3") || info.api_version.starts_with("1.4"), "{}", info.api_version);
    assert!(ctx.timings.instance.as_nanos() > 0 && ctx.timings.device.as_nanos() > 0);
    let listed = ashlar::gpu::list_devices().unwrap();
    assert!(listed.iter().any(|(c, i)| c.unusable.is_none() && i.name == info.name));
    finish(ctx);
}

#[test]
fn unknown_device_selector_names_the_devices() {
    let opts = ContextOptions { device: Some("no-such-gpu-xyz".into()), ..ContextOptions::default().with_validation(true) };
    let err = Context::new(&opts).err().expect("no device matches");
    let text = err.to_string();
    assert!(matches!(err, Error::DeviceNotFound { .. }), "{text}");
    assert!(text.contains("ASHLAR_DEVICE=\"no-such-gpu-xyz\"") && text.contains("[0]"), "{text}");
}

#[test]
fn missing_loader_says_what_to_install() {
    let opts = ContextOptions { loader: Some("/nonexistent/libvulkan.so.1".into()), ..ContextOptions::default() };
    let text = Context::new(&opts).err().expect("no loader there").to_string();
    assert!(text.contains("install the Debian package libvulkan1"), "{text}");
}

#[test]
fn unsupported_msaa_names_the_supported_counts() {
    let ctx = context();
    let supported = ctx.info().msaa_counts.clone();
    let bad = [2u32, 8, 16, 64, 3].into_iter().find(|n| !supported.contains(n)).unwrap();
    let err = Renderer::new(&ctx, TargetDesc::new(64, 64).samples(bad)).err().unwrap();
    let text = err.to_string();
    assert!(matches!(err, Error::UnsupportedSamples { .. }), "{text}");
    assert!(text.contains(&format!("{bad}x MSAA")) && text.contains(&format!("{supported:?}")), "{text}");
    finish(ctx);
}

#[test]
fn image_sizes_beyond_the_device_name_the_limit() {
    let ctx = context();
    let limit = ctx.info().max_image_dimension_2d;
    let err = Renderer::new(&ctx, TargetDesc::new(limit + 1, 16)).err().unwrap().to_string();
    assert!(err.contains(&format!("maxImageDimension2D = {limit}")) && err.contains(&format!("{}x16", limit + 1)), "{err}");
    let err = Renderer::new(&ctx, TargetDesc::new(0, 16)).err().unwrap().to_string();
    assert!(err.contains("0x16") && err.contains("at least 1"), "{err}");
    finish(ctx);
}

fn pipeline_with(ctx: &Context, fragment: Shader, bindings: &[Binding], push: u32) -> ashlar::Result<Pipeline> {
    pipeline_with_layout(ctx, fragment, bindings, push, ashlar::demo::Vertex::layout())
}

fn pipeline_with_layout(
    ctx: &Context,
    fragment: Shader,
    bindings: &[Binding],
    push: u32,
    vertex_layout: ashlar::gpu::VertexLayout,
) -> ashlar::Result<Pipeline> {
    Pipeline::graphics(
        ctx.device(),
        &GraphicsDesc {
            name: "mismatch probe",
            vertex: shader::MESH_VERT,
            fragment: Some(fragment),
            vertex_layout,
            color_format: Some(vk::Format::R8G8B8A8_SRGB),
            depth_format: None,
            samples: 1,
            cull: CullMode::Back,
            depth: DepthTest::Off,
            blend: Default::default(),
            bindings,
            push_constant_size: push,
            specialization: &[],
            depth_bias: None,
            tessellation: None,
            strip: false,
            wireframe: false,
            lines: None,
        },
    )
}

#[test]
fn shader_layout_mismatches_name_shader_and_binding() {
    let ctx = context();
    // Rust thinks binding 0 is a texture; the shader has a uniform block there.
    let err = pipeline_with(&ctx, shader::COLOR_FRAG, &[Binding::texture(0, 0)], 0).err().unwrap().to_string();
    assert!(err.contains("mesh.vert + color.frag") && err.contains("set 0 binding 0"), "{err}");
    assert!(err.contains("UNIFORM_BUFFER") && err.contains("COMBINED_IMAGE_SAMPLER"), "{err}");
    // Rust forgets the texture the fragment shader samples.
    let err = pipeline_with(&ctx, shader::TEXTURED_FRAG, &[Binding::uniform(0, 0)], 0).err().unwrap().to_string();
    assert!(err.contains("set 0 binding 1") && err.contains("never binds"), "{err}");
    // Rust binds something no shader declares.
    let err = pipeline_with(&ctx, shader::COLOR_FRAG, &[Binding::uniform(0, 0), Binding::uniform(1, 0)], 0).err().unwrap().to_string();
    assert!(err.contains("set 1 binding 0") && err.contains("do not declare"), "{err}");
    // Push constants the shaders do not expect.
    let err = pipeline_with(&ctx, shader::COLOR_FRAG, &[Binding::uniform(0, 0)], 16).err().unwrap().to_string();
    assert!(err.contains("0 bytes of push constants") && err.contains("Rust pushes 16"), "{err}");
    // A shader name that was never compiled (only a user's string can name one).
    let err = Shader::named("missing.frag").unwrap_err().to_string();
    assert!(err.contains("\"missing.frag\""), "{err}");
    // And the matching declaration works.
    pipeline_with(&ctx, shader::TEXTURED_FRAG, &[Binding::uniform(0, 0), Binding::texture(0, 1)], 0).unwrap();
    finish(ctx);
}

#[test]
fn reflection_reads_bindings_and_stages() {
    let vs = shader::reflect(shader::MESH_VERT).unwrap();
    let fs = shader::reflect(shader::TEXTURED_FRAG).unwrap();
    let merged = shader::merge(&[("mesh.vert", vs), ("textured.frag", fs)]).unwrap();
    let (ubo, ubo_stages) = merged.bindings[&(0, 0)];
    let (tex, tex_stages) = merged.bindings[&(0, 1)];
    assert_eq!(ubo, Binding::uniform(0, 0));
    assert_eq!(ubo_stages, vk::ShaderStageFlags::VERTEX);
    assert_eq!(tex, Binding::texture(0, 1));
    assert_eq!(tex_stages, vk::ShaderStageFlags::FRAGMENT);
    assert!(Shader::all().count() >= 5);
    for s in Shader::all() {
        shader::reflect(s).unwrap_or_else(|e| panic!("{s}: {e}"));
        assert_eq!(Shader::named(s.name()).unwrap(), s);
    }
}

#[test]
fn output_to_an_unwritable_place_is_an_error_and_keeps_the_old_file() {
    let ctx = context();
    let desc = TargetDesc::new(32, 32);
    let mut r = Renderer::new(&ctx, desc).unwrap();
    let tri = Triangle::new(&ctx, &desc).unwrap();
    r.render(&[&tri]).unwrap();
    let pixels = r.pixels().unwrap();
    let err = pixels.save(std::path::Path::new("/nonexistent-dir/x.png")).unwrap_err().to_string();
    assert!(err.contains("/nonexistent-dir/x.png"), "{err}");
    // A failed save leaves an existing file as it was.
    let dir = common::out_dir();
    std::fs::create_dir_all(&dir).unwrap();
    let kept = dir.join("keep-me.bmpx");
    std::fs::write(&kept, b"old").unwrap();
    let err = pixels.save(&kept).unwrap_err().to_string();
    assert!(err.contains("keep-me.bmpx"), "{err}");
    assert_eq!(std::fs::read(&kept).unwrap(), b"old");
    // Saving over an existing file replaces it whole.
    let path = dir.join("replace-me.png");
    std::fs::write(&path, b"old").unwrap();
    pixels.save(&path).unwrap();
    assert_eq!(image::open(&path).unwrap().to_rgba8(), r.rgba8().unwrap());
    drop((tri, r));
    finish(ctx);
}

/// Issue 9.16: validation warnings fail a test like errors do (unless allow-listed with a
/// reason in `gpu::debug::ALLOWED_WARNINGS`). A vertex attribute the vertex shader does not
/// read is a (performance) warning of the core validation layer: the helper must reject it.
#[test]
fn validation_warnings_fail_tests_too() {
    let ctx = context();
    let report = ctx.report();
    // A vertex attribute (location 7) that mesh.vert never reads.
    let mut layout = ashlar::demo::Vertex::layout();
    layout.attributes.push(ashlar::gpu::VertexAttribute { location: 7, format: vk::Format::R32_SFLOAT, offset: 0 });
    let pipeline = pipeline_with_layout(&ctx, shader::COLOR_FRAG, &[Binding::uniform(0, 0)], 0, layout).unwrap();
    drop(pipeline);
    drop(ctx);
    assert_eq!(report.errors(), 0);
    assert!(report.warnings() > 0, "the unread output must be reported: {:?}", report.messages());
    let rejected = std::panic::catch_unwind(|| assert_no_validation_errors(&report));
    assert!(rejected.is_err(), "a warning must fail the check");
}

/// `Graph::run`: a split pass recorded again in one submission and across submissions, the
/// barriers between its recordings derived (synchronization validation is on: a missing one
/// fails), the host seeing its outputs between submissions, and a pass that is not split
/// refused when it asks to go again.
#[test]
fn a_split_pass_is_recorded_again_within_and_across_submissions() {
    use ashlar::gpu::barrier::BufferAccess;
    use ashlar::render::graph::{GraphBuilder, Split, Step};
    let ctx = context();
    let usage = vk::BufferUsageFlags::TRANSFER_SRC | vk::BufferUsageFlags::TRANSFER_DST;
    let mut work = Buffer::new(ctx.device(), BufferDesc { size: 20, usage, memory: BufferMemory::Readback }, "split work").unwrap();
    work.write(&[0; 20]).unwrap();
    let out = Buffer::new(ctx.device(), BufferDesc { size: 20, usage, memory: BufferMemory::Readback }, "split out").unwrap();
    let build = |count_split: bool| {
        let mut g = GraphBuilder::new();
        let (w, o) = (g.import_buffer("work", work.handle()), g.import_buffer("out", out.handle()));
        g.output(w);
        g.output(o);
        g.pass("count", "count", |p| {
            p.buffer(w, BufferAccess::TransferDst);
            if count_split {
                p.split();
            }
        });
        g.pass("copy", "copy", |p| {
            p.buffer(w, BufferAccess::TransferSrc).buffer(o, BufferAccess::TransferDst);
        });
        g.compile().unwrap()
    };
    let mut graph = build(true);
    assert!(graph.describe()[0].contains("[split]"), "{:?}", graph.describe());
    let mut cmds = ashlar::gpu::Commands::new(ctx.device(), "split").unwrap();
    let asks = [Split::Again, Split::Again, Split::Submit, Split::Again, Split::Done];
    let words = |b: &Buffer| -> Vec<u32> { bytemuck::pod_collect_to_vec(b.mapped().unwrap()) };
    let mut calls = 0;
    let mut seen_between = Vec::new();
    graph
        .run(
            &mut cmds,
            0,
            |_| false,
            |step, dev, cmd| {
                let Step::Pass(&name) = step else { return Ok(Split::Done) };
                if name == "copy" {
                    // SAFETY: both buffers are live, 20 bytes, with the transfer usages.
                    unsafe {
                        dev.cmd_copy_buffer(cmd, work.handle(), out.handle(), &[vk::BufferCopy { src_offset: 0, dst_offset: 0, size: 20 }])
                    };
                    return Ok(Split::Done);
                }
                if calls == 3 {
                    seen_between = words(&work);
                }
                // SAFETY: as above; word `calls` of the buffer.
                unsafe { dev.cmd_fill_buffer(cmd, work.handle(), calls as u64 * 4, 4, calls + 1) };
                calls += 1;
                Ok(asks[calls as usize - 1])
            },
        )
        .unwrap();
    assert_eq!(calls, 5);
    assert_eq!(seen_between, [1, 2, 3, 0, 0], "the first submission ran and was visible before the fourth recording");
    assert_eq!(words(&out), [1, 2, 3, 4, 5]);
    // Between the five fills four barriers, one before the copy, and the host's: at least six.
    assert!(graph.barriers_last() >= 6, "{} barriers", graph.barriers_last());
    let mut plain = build(false);
    let err = plain.run(&mut cmds, 0, |_| false, |_, _, _| Ok(Split::Again)).unwrap_err();
    assert!(err.to_string().contains("count") && err.to_string().contains("not split"), "{err}");
    drop((cmds, work, out));
    finish(ctx);
}

/// Two transient buffers that no pass uses at the same time share their memory, and what
/// each was filled with is what its copy out holds, frame after frame (the graph's barrier
/// before the second's fill waits for the first's copy; synchronization validation is on).
#[test]
fn transient_buffers_that_never_meet_share_their_memory() {
    use ashlar::gpu::barrier::BufferAccess;
    use ashlar::render::graph::{GraphBuilder, Split, Step};
    let ctx = context();
    let usage = vk::BufferUsageFlags::TRANSFER_SRC | vk::BufferUsageFlags::TRANSFER_DST;
    let out = |name| Buffer::new(ctx.device(), BufferDesc { size: 4096, usage, memory: BufferMemory::Readback }, name).unwrap();
    let outs = [out("out a"), out("out b")];
    let mut g = GraphBuilder::new();
    let transients = [g.transient_buffer("a", 4096, usage), g.transient_buffer("b", 4096, usage)];
    for (k, (t, o)) in transients.iter().zip(&outs).enumerate() {
        let o = g.import_buffer(&format!("out {k}"), o.handle());
        g.output(o);
        g.pass((k, true), format!("fill {k}"), |p| {
            p.buffer(*t, BufferAccess::TransferDst);
        });
        g.pass((k, false), format!("copy {k}"), |p| {
            p.buffer(*t, BufferAccess::TransferSrc).buffer(o, BufferAccess::TransferDst);
        });
    }
    let mut graph = g.compile().unwrap();
    let mut cmds = ashlar::gpu::Commands::new(ctx.device(), "transients").unwrap();
    let err = graph.run(&mut cmds, 0, |_| false, |_, _, _| Ok(Split::Done)).unwrap_err();
    assert!(err.to_string().contains("Graph::allocate"), "{err}");
    graph.allocate(ctx.device()).unwrap();
    let (needed, block) = graph.transient_memory();
    assert_eq!(needed, 8192);
    assert!((4096..8192).contains(&block), "one buffer's bytes for both: {block}");
    let raw = transients.map(|t| graph.transient(t).unwrap().handle());
    for frame in 0..3u32 {
        graph
            .run(
                &mut cmds,
                0,
                |_| false,
                |step, dev, cmd| {
                    let Step::Pass(&(k, fill)) = step else { return Ok(Split::Done) };
                    // SAFETY: live 4096-byte buffers with the transfer usages.
                    unsafe {
                        if fill {
                            dev.cmd_fill_buffer(cmd, raw[k], 0, vk::WHOLE_SIZE, 10 * frame + k as u32 + 1);
                        } else {
                            dev.cmd_copy_buffer(
                                cmd,
                                raw[k],
                                outs[k].handle(),
                                &[vk::BufferCopy { src_offset: 0, dst_offset: 0, size: 4096 }],
                            );
                        }
                    }
                    Ok(Split::Done)
                },
            )
            .unwrap();
        for (k, o) in outs.iter().enumerate() {
            let words: Vec<u32> = bytemuck::pod_collect_to_vec(o.mapped().unwrap());
            assert!(words.iter().all(|w| *w == 10 * frame + k as u32 + 1), "frame {frame}, buffer {k}: {:?}", &words[..4]);
        }
    }
    drop((cmds, graph, outs));
    finish(ctx);
}

/// Two transient images that no pass uses at the same time share their memory, and what
/// each was cleared to is what its copy out holds, frame after frame (the graph's barrier
/// before the second's clear starts it from UNDEFINED and waits for the first's copy;
/// synchronization validation is on).
#[test]
fn transient_images_that_never_meet_share_their_memory() {
    use ashlar::gpu::barrier::{BufferAccess, ImageAccess};
    use ashlar::gpu::{ColorFormat, ImageDesc};
    use ashlar::render::graph::{GraphBuilder, Split, Step};
    let ctx = context();
    let (w, h) = (16u32, 16u32);
    let desc = ImageDesc::color(w, h, ColorFormat::Rgba8Unorm).usage(vk::ImageUsageFlags::TRANSFER_SRC | vk::ImageUsageFlags::TRANSFER_DST);
    let size = (w * h * 4) as u64;
    let out = |name| {
        Buffer::new(ctx.device(), BufferDesc { size, usage: vk::BufferUsageFlags::TRANSFER_DST, memory: BufferMemory::Readback }, name)
            .unwrap()
    };
    let outs = [out("out a"), out("out b")];
    let mut g = GraphBuilder::new();
    let transients = [g.transient_image("a", desc), g.transient_image("b", desc)];
    for (k, (t, o)) in transients.iter().zip(&outs).enumerate() {
        let o = g.import_buffer(&format!("out {k}"), o.handle());
        g.output(o);
        g.pass((k, true), format!("clear {k}"), |p| {
            p.image_discarding(*t, ImageAccess::TransferDst);
        });
        g.pass((k, false), format!("copy {k}"), |p| {
            p.image(*t, ImageAccess::TransferSrc).buffer(o, BufferAccess::TransferDst);
        });
    }
    let mut graph = g.compile().unwrap();
    graph.allocate(ctx.device()).unwrap();
    let (needed, block) = graph.transient_memory();
    assert!(needed >= 2 * size, "{needed}");
    assert!((size..needed).contains(&block), "one image's bytes for both: {block} of {needed}");
    let raw = transients.map(|t| graph.transient_image(t).unwrap().handle());
    let mut cmds = ashlar::gpu::Commands::new(ctx.device(), "transient images").unwrap();
    let range =
        vk::ImageSubresourceRange { aspect_mask: vk::ImageAspectFlags::COLOR, level_count: 1, layer_count: 1, ..Default::default() };
    for frame in 0..3u32 {
        let value = |k: usize| (20 * frame + 50 * k as u32 + 10) as f32 / 255.0;
        graph
            .run(
                &mut cmds,
                0,
                |_| false,
                |step, dev, cmd| {
                    let Step::Pass(&(k, clear)) = step else { return Ok(Split::Done) };
                    // SAFETY: live images in the layouts the graph put them in; the buffers
                    // hold the whole image.
                    unsafe {
                        if clear {
                            let color = vk::ClearColorValue { float32: [value(k), 0.0, 0.0, 1.0] };
                            dev.cmd_clear_color_image(cmd, raw[k], vk::ImageLayout::TRANSFER_DST_OPTIMAL, &color, &[range]);
                        } else {
                            let region = vk::BufferImageCopy::default()
                                .image_subresource(vk::ImageSubresourceLayers {
                                    aspect_mask: vk::ImageAspectFlags::COLOR,
                                    mip_level: 0,
                                    base_array_layer: 0,
                                    layer_count: 1,
                                })
                                .image_extent(vk::Extent3D { width: w, height: h, depth: 1 });
                            dev.cmd_copy_image_to_buffer(cmd, raw[k], vk::ImageLayout::TRANSFER_SRC_OPTIMAL, outs[k].handle(), &[region]);
                        }
                    }
                    Ok(Split::Done)
                },
            )
            .unwrap();
        for (k, o) in outs.iter().enumerate() {
            let texels = o.mapped().unwrap();
            let want = [(20 * frame + 50 * k as u32 + 10) as u8, 0, 0, 255];
            assert!(texels.chunks_exact(4).all(|t| t == want), "frame {frame}, image {k}: {:?}", &texels[..8]);
        }
    }
    drop((cmds, graph, outs));
    finish(ctx);
}

//! The frame graph's walk over a plan, on the device: each kind by the pass that draws it,
//! steps in order and split steps again, the host's post-processing through every pass, and
//! a kind nothing draws refused by name.

use super::*;
use crate::gpu::{Commands, Context, ContextOptions};
use crate::render::plan::FramePlan;
use crate::scene::{Scene, SceneDesc};

/// A kind of frame whose recordings lend a list of the steps recorded.
struct Probe;

impl FrameKind for Probe {
    type Frame<'a> = Vec<(u32, usize)>;
    type Bindings<'a> = ();
}

/// Draws `Opaque` as two compute steps kept for their side effects, the second asking to be
/// recorded `again` more times; scales the exposure by 2.
struct Steps {
    again: u32,
}

impl FramePass<Probe> for Steps {
    fn draws(&self, kind: PassKind) -> bool {
        kind == PassKind::Opaque
    }

    fn declare(&mut self, _kind: PassKind, d: &mut Declare<'_>) -> Result<()> {
        d.node(0, "first", |u| {
            u.side_effect();
        });
        d.node(1, "second", |u| {
            u.side_effect().split();
        });
        Ok(())
    }

    fn record(&mut self, step: u32, r: &Rec<'_>, seen: &mut Vec<(u32, usize)>) -> Result<Split> {
        seen.push((step, r.slot));
        if step == 1 && self.again > 0 {
            self.again -= 1;
            return Ok(Split::Again);
        }
        Ok(Split::Done)
    }

    fn post(&self, _slot: usize, post: Post, _stats: &mut RenderStats) -> Result<Post> {
        Ok(match post {
            Post::Encode { tonemap, exposure, encoding } => Post::Encode { tonemap, exposure: 2.0 * exposure, encoding },
            post => post,
        })
    }
}

fn plan(passes: Vec<PassKind>) -> FramePlan {
    let scene = Scene::from_desc(&SceneDesc::default(), std::path::Path::new("."), "frame graph test").expect("an empty scene");
    FramePlan { passes, ..FramePlan::new(&scene) }
}

#[test]
fn each_kind_is_recorded_by_the_pass_that_draws_it_and_a_kind_nothing_draws_is_refused() {
    let ctx = Context::new(&ContextOptions::default().with_validation(true)).expect("a Vulkan device");
    let over = |plan| Over { ctx: &ctx, plan, slots: 1, target: None, staged: Vec::new(), pixels: Vec::new() };
    let opaque = plan(vec![PassKind::Opaque]);
    let mut frame = FrameGraph::<Probe>::build(&over(&opaque), vec![Box::new(Steps { again: 2 })]).unwrap();
    let mut commands = Commands::new(ctx.device(), "frame graph test").unwrap();
    let mut seen = Vec::new();
    frame.run(&mut commands, 0, |_| false, &mut seen).unwrap();
    assert_eq!(seen, [(0, 0), (1, 0), (1, 0), (1, 0)], "the steps in order, the split one three times");
    assert_eq!(frame.get::<Steps>().map(|s| s.again), Some(0));
    // Left out as the tracer leaves out its reset when a frame goes on.
    seen.clear();
    let first = NodeId::Pass { pass: frame.index_of::<Steps>().unwrap(), step: 0 };
    frame.run(&mut commands, 0, |n| *n == first, &mut seen).unwrap();
    assert_eq!(seen, [(1, 0)]);

    let tonemap = crate::scene::Tonemap::Aces;
    let post = Post::Encode { tonemap, exposure: 1.5, encoding: crate::scene::Encoding::Srgb };
    let after = frame.post(0, post, &mut RenderStats::default()).unwrap();
    assert_eq!(after, Post::Encode { tonemap, exposure: 3.0, encoding: crate::scene::Encoding::Srgb });

    // Nothing draws the opaque pass, and no target copies the picture out.
    let e = FrameGraph::<Probe>::build(&over(&opaque), Vec::new()).err().expect("refused");
    assert!(e.to_string().contains("pass opaque") && e.to_string().contains("nothing draws it"), "{e}");
    let readback = plan(vec![PassKind::Opaque, PassKind::Readback]);
    let e = FrameGraph::<Probe>::build(&over(&readback), vec![Box::new(Steps { again: 0 })]).err().expect("refused");
    assert!(e.to_string().contains("pass readback"), "{e}");
    drop((frame, commands));
    let report = ctx.report();
    drop(ctx);
    assert_eq!(report.errors(), 0, "{:?}", report.messages());
}

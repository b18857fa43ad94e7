//! The lights' order in the light buffer (grouped by kind, shadowed first) and the group
//! sizes the forward shaders are specialized on.

use crate::scene::Scene;

/// How many lights of each kind the light buffer holds, in buffer order. The forward shaders
/// get these as specialization constants 2-6 (`lights.glsl`): constant loop bounds, and
/// only the code of the kinds present.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct LightGroups {
    pub directional_shadowed: u32,
    pub directional: u32,
    pub point: u32,
    pub spot_shadowed: u32,
    pub spot: u32,
}

impl LightGroups {
    pub fn total(&self) -> u32 {
        self.directional_shadowed + self.directional + self.point + self.spot_shadowed + self.spot
    }

    /// (constant id, value) pairs for the pipelines.
    pub fn specialization(&self) -> [(u32, u32); 5] {
        [(2, self.directional_shadowed), (3, self.directional), (4, self.point), (5, self.spot_shadowed), (6, self.spot)]
    }
}

/// The non-ambient lights in buffer order (grouped by kind, shadowed first, scene order
/// within a group), and the group sizes.
pub(super) fn group_lights(scene: &Scene, shadowed: &[usize]) -> (Vec<usize>, LightGroups) {
    use crate::scene::LightKind;
    let group = |i: usize| -> Option<usize> {
        let s = shadowed.contains(&i);
        match scene.lights[i].kind {
            LightKind::Ambient => None,
            LightKind::Directional => Some(if s { 0 } else { 1 }),
            LightKind::Point => Some(2),
            LightKind::Spot => Some(if s { 3 } else { 4 }),
        }
    };
    let mut order: Vec<(usize, usize)> = (0..scene.lights.len()).filter_map(|i| group(i).map(|g| (g, i))).collect();
    order.sort();
    let mut n = [0u32; 5];
    order.iter().for_each(|(g, _)| n[*g] += 1);
    let groups = LightGroups { directional_shadowed: n[0], directional: n[1], point: n[2], spot_shadowed: n[3], spot: n[4] };
    (order.into_iter().map(|(_, i)| i).collect(), groups)
}

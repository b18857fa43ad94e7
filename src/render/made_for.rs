//! What a renderer was made for: the parts of a scene every integrator builds its pipelines,
//! buffers or solution from once. A later frame's scene that differs in one of them is
//! refused with what differs (the renderer would draw with stale work); what an integrator
//! also fixes (the rasterizer's instance capacity, a ray tracer's render settings,
//! radiosity's transforms and solver settings) is kept only by the one that needs it.
//! Compared in place every frame, without copying the scene.

use glam::DMat4;

use crate::error::{Error, Result};
use crate::scene::{LightKind, MaterialDesc, OutputDesc, RadiosityDesc, RenderDesc, Scene};

/// A light as the shaders are specialized for it: kind, shadow flag, lights nothing.
type LightSignature = (LightKind, bool, bool);

#[derive(Debug, Clone, PartialEq)]
pub(crate) struct MadeFor {
    /// Each object's (mesh, material).
    parts: Vec<(usize, usize)>,
    materials: Vec<MaterialDesc>,
    output: OutputDesc,
    /// The rasterizer and the ray tracers: each light's kind, shadow flag and whether it
    /// lights nothing (a zero-width spot), which choose the light groups their shaders are
    /// specialized for, and whether there is an environment, which chooses shader variants.
    lit: Option<(Vec<LightSignature>, bool)>,
    /// The rasterizer: whether it draws the skybox (a pass of its own; the tracers read the
    /// flag each frame).
    skybox: Option<bool>,
    /// Each object's instance count: the tracers' top level and radiosity's solution are
    /// made for them (the rasterizer checks its instance capacity instead).
    counts: Option<Vec<usize>>,
    /// Ray tracers: the render settings their shader is specialized for.
    traced: Option<RenderDesc>,
    /// Radiosity: the solution's transforms and settings.
    solved: Option<(Vec<DMat4>, RadiosityDesc)>,
}

fn light(l: &crate::scene::Light) -> LightSignature {
    (l.kind, l.shadow, l.lights_nothing())
}

/// Every instance's transform, object by object.
pub(crate) fn transforms(scene: &Scene) -> impl Iterator<Item = &DMat4> {
    scene.objects.iter().flat_map(|o| o.transforms.iter())
}

fn instance_counts(scene: &Scene) -> Vec<usize> {
    scene.objects.iter().map(|o| o.transforms.len()).collect()
}

impl MadeFor {
    /// What the rasterizer fixes (instances may grow up to its capacity, which it checks).
    pub fn raster(scene: &Scene) -> MadeFor {
        MadeFor {
            parts: scene.objects.iter().map(|o| (o.mesh, o.material)).collect(),
            materials: scene.materials.iter().map(|m| m.desc.clone()).collect(),
            output: scene.output.clone(),
            lit: Some((scene.lights.iter().map(light).collect(), scene.environment.is_some())),
            skybox: Some(scene.skybox),
            counts: None,
            traced: None,
            solved: None,
        }
    }

    pub fn traced(scene: &Scene) -> MadeFor {
        MadeFor { skybox: None, counts: Some(instance_counts(scene)), traced: Some(scene.render.clone()), ..Self::raster(scene) }
    }

    pub fn radiosity(scene: &Scene) -> MadeFor {
        // The solution lights itself with its emitters and is drawn unlit: lights, skybox and
        // environment take no part.
        MadeFor {
            lit: None,
            skybox: None,
            counts: Some(instance_counts(scene)),
            solved: Some((transforms(scene).copied().collect(), scene.radiosity.clone())),
            ..Self::raster(scene)
        }
    }

    /// What of `scene` differs from what this was made for, in the words of an error.
    pub fn difference(&self, scene: &Scene) -> Option<&'static str> {
        let parts =
            self.parts.len() == scene.objects.len() && scene.objects.iter().zip(&self.parts).all(|(o, p)| (o.mesh, o.material) == *p);
        if !parts {
            return Some("its meshes or objects differ from the scene this renderer was made for");
        }
        if !self.materials.iter().eq(scene.materials.iter().map(|m| &m.desc)) {
            return Some("its materials differ from the scene this renderer was made for (materials are uploaded once)");
        }
        if self.output != scene.output {
            return Some("its output settings differ from the scene this renderer was made for");
        }
        if let Some((lights, environment)) = &self.lit {
            if !lights.iter().copied().eq(scene.lights.iter().map(light)) || *environment != scene.environment.is_some() {
                return Some("its lights, shadows or environment differ from the scene this renderer was made for");
            }
        }
        if self.skybox.is_some_and(|s| s != scene.skybox) {
            return Some("its skybox differs from the scene this renderer was made for");
        }
        if self.counts.as_ref().is_some_and(|c| *c != instance_counts(scene)) {
            return Some("its objects' instance counts differ from the scene this renderer was made for");
        }
        if self.traced.as_ref().is_some_and(|r| *r != scene.render) {
            return Some("its render settings differ from the scene this renderer was made for");
        }
        if let Some((placed, settings)) = &self.solved {
            if !placed.iter().eq(transforms(scene)) || *settings != scene.radiosity {
                return Some("its transforms or radiosity settings differ from those the solution was made for (make a new renderer)");
            }
        }
        None
    }

    /// `Err` naming the scene's file and what differs, if anything does.
    pub fn check(&self, scene: &Scene) -> Result<()> {
        match self.difference(scene) {
            Some(problem) => Err(refused(scene, problem)),
            None => Ok(()),
        }
    }
}

/// The error for a scene this renderer cannot draw.
pub(crate) fn refused(scene: &Scene, problem: &str) -> Error {
    Error::Scene { file: scene.source.clone(), key: "(scene)".into(), problem: format!("cannot render with this renderer: {problem}") }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::{EnvironmentDesc, LightDesc, Primitive, SceneDesc};

    fn scene(edit: impl FnOnce(&mut SceneDesc)) -> Scene {
        let mut d = SceneDesc::default();
        // A reflecting material keeps the environment in the scene with or without the skybox.
        let m = crate::scene::MaterialDesc { environment: crate::scene::EnvironmentMode::Reflect, ..Default::default() };
        d.materials.insert("m".into(), m);
        let mesh = crate::scene::MeshDesc { primitive: Some(Primitive::Sphere), ..Default::default() };
        d.objects.push(crate::scene::ObjectDesc { mesh, material: "m".into(), ..Default::default() });
        d.lights.push(LightDesc::default());
        d.environment = Some(EnvironmentDesc { size: 4, skybox: false, ..Default::default() });
        edit(&mut d);
        Scene::from_desc(&d, std::path::Path::new("."), "t.toml").unwrap()
    }

    #[test]
    fn each_integrator_refuses_what_it_fixes_and_names_it() {
        let base = scene(|_| {});
        let cases: [(&str, Scene); 7] = [
            ("materials", scene(|d| d.materials.get_mut("m").unwrap().diffuse = [0.1, 0.2, 0.3])),
            ("shadows", scene(|d| d.lights[0].shadow = !d.lights[0].shadow)),
            ("output", scene(|d| d.output.width += 1)),
            ("render settings", scene(|d| d.render.samples_per_pixel += 1)),
            ("transforms", scene(|d| d.objects[0].transform.translate = [0.0, 1.0, 0.0])),
            ("skybox", scene(|d| d.environment = Some(EnvironmentDesc { size: 4, skybox: true, ..Default::default() }))),
            ("instance counts", scene(|d| d.objects[0].instances = vec![Default::default(), Default::default()])),
        ];
        let (raster, traced, solved) = (MadeFor::raster(&base), MadeFor::traced(&base), MadeFor::radiosity(&base));
        for m in [&raster, &traced, &solved] {
            assert_eq!(m.difference(&base), None);
        }
        for (what, s) in &cases {
            let says = |m: &MadeFor| m.difference(s).is_some_and(|p| p.contains(what));
            match *what {
                "render settings" => assert!(says(&traced) && raster.difference(s).is_none() && solved.difference(s).is_none()),
                "transforms" => assert!(says(&solved) && raster.difference(s).is_none() && traced.difference(s).is_none()),
                "shadows" => assert!(says(&raster) && says(&traced) && solved.difference(s).is_none()),
                // The tracers read the skybox flag each frame.
                "skybox" => assert!(
                    says(&raster) && traced.difference(s).is_none() && solved.difference(s).is_none(),
                    "{:?} {:?} {:?}",
                    raster.difference(s),
                    traced.difference(s),
                    solved.difference(s)
                ),
                // The rasterizer checks its instance capacity itself.
                "instance counts" => assert!(says(&traced) && says(&solved) && raster.difference(s).is_none()),
                _ => assert!(says(&raster) && says(&traced) && says(&solved), "{what}"),
            }
        }
        let err = traced.check(&cases[0].1).unwrap_err().to_string();
        assert!(err.contains("t.toml") && err.contains("cannot render with this renderer"), "{err}");
    }
}

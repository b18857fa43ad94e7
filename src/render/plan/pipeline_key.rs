//! A forward pipeline's key (what of a material changes the pipeline) and the shader
//! stages and bindings it takes: the typed variants the key picks, so no shader name is
//! built from strings.

use crate::gpu::shader::{self, Binding, DisplaceTese, ForwardFrag, ForwardVert, PatchTese, Shader, UnlitFrag};
use crate::render::bindings::{ENVIRONMENT, FRAME, INSTANCES, LIGHTS, MATERIALS, SHADOW_MAPS, SHADOW_MATRICES};
use crate::scene::{Scene, ShadingModel};

/// One graphics pipeline of the forward pass.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct PipelineKey {
    pub model: ShadingModel,
    pub double_sided: bool,
    pub blend: bool,
    /// Diffuse, normal and bump maps present.
    pub maps: [bool; 3],
    pub procedural: bool,
    pub environment: bool,
    /// A displacement map: tessellation stages, or (without them) a CPU-subdivided mesh.
    pub displaced: bool,
    /// Bicubic patches cut and evaluated in tessellation shaders (else the mesh the CPU
    /// tessellated at load draws as any other).
    pub patches: bool,
    /// Edges only (polygon mode LINE).
    pub wireframe: bool,
}

/// A forward pipeline's shader stages.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Stages {
    pub vertex: Shader,
    /// Control and evaluation shaders.
    pub tessellation: Option<(Shader, Shader)>,
    pub fragment: Shader,
}

impl Stages {
    pub fn names(&self) -> String {
        let mut n = vec![self.vertex.name()];
        if let Some((c, e)) = &self.tessellation {
            n.extend([c.name(), e.name()]);
        }
        n.push(self.fragment.name());
        n.join(" + ")
    }
}

impl PipelineKey {
    pub fn of(m: &crate::scene::Material) -> PipelineKey {
        PipelineKey {
            model: m.desc.model,
            double_sided: m.desc.double_sided,
            blend: m.transparent(),
            maps: [m.maps[0].is_some(), m.maps[1].is_some(), m.maps[2].is_some()],
            procedural: m.desc.procedural.is_some(),
            environment: m.desc.environment != crate::scene::EnvironmentMode::None,
            displaced: m.maps[crate::scene::DISPLACEMENT_SLOT].is_some(),
            patches: false,
            wireframe: m.desc.wireframe,
        }
    }

    /// The key of an object: its material's, and whether its mesh is patches that the GPU
    /// tessellates (not with a displacement or normal map: those draw the CPU's mesh, which
    /// has the displacement applied and the tangents).
    pub fn of_object(scene: &Scene, o: &crate::scene::Object, gpu_patches: bool) -> PipelineKey {
        let mut k = PipelineKey::of(&scene.materials[o.material]);
        k.patches = gpu_patches && scene.meshes[o.mesh].patches.is_some() && !k.displaced && !k.tangents();
        k
    }

    /// The stages read control points and instances per patch, from storage buffers.
    pub fn tessellated(&self, tessellate: bool) -> bool {
        tessellate && (self.displaced || self.patches)
    }
    pub fn tangents(&self) -> bool {
        self.maps[1]
    }
}

impl PipelineKey {
    pub fn lit(&self) -> bool {
        self.model != ShadingModel::Unlit
    }

    /// The shader stages, given whether the scene has shadows and whether displacement is
    /// tessellated on the GPU (else the mesh was subdivided on the CPU and draws as any other).
    pub fn stages(&self, shadows: bool, tessellate: bool) -> Stages {
        let (vertex, fragment) = self.shaders(shadows);
        let procedural = self.procedural;
        if self.patches && tessellate {
            let tese = PatchTese { procedural }.shader();
            return Stages { vertex: shader::PATCH_VERT, tessellation: Some((shader::PATCH_TESC, tese)), fragment };
        }
        if self.displaced && tessellate {
            let tese = DisplaceTese { procedural }.shader();
            return Stages { vertex: shader::DISPLACE_VERT, tessellation: Some((shader::DISPLACE_TESC, tese)), fragment };
        }
        Stages { vertex, tessellation: None, fragment }
    }

    /// The vertex and fragment shaders, given whether the scene has shadows (Gouraud lights
    /// per vertex, so it takes no shadows; unlit has no lights at all).
    fn shaders(&self, shadows: bool) -> (Shader, Shader) {
        let [diffuse, normal, bump] = self.maps;
        let procedural = self.procedural;
        let vertex = ForwardVert { tangents: self.tangents(), procedural, ..Default::default() }.shader();
        match self.model {
            ShadingModel::Gouraud => (ForwardVert { gouraud: true, ..Default::default() }.shader(), shader::GOURAUD_FRAG),
            ShadingModel::Unlit => (vertex, UnlitFrag { diffuse, procedural }.shader()),
            _ => (vertex, ForwardFrag { shadows, diffuse, normal, bump, procedural, env: self.environment }.shader()),
        }
    }

    /// What Rust binds for these shaders; checked against their reflection.
    pub fn bindings(&self, shadows: bool, tessellate: bool) -> Vec<Binding> {
        // Instances are per-instance vertex attributes, but for the tessellation stages,
        // which read them per patch from the storage buffer.
        let mut b = if self.tessellated(tessellate) { vec![FRAME, INSTANCES, MATERIALS] } else { vec![FRAME, MATERIALS] };
        if self.lit() {
            b.push(LIGHTS);
        }
        if shadows && self.lit() && self.model != ShadingModel::Gouraud {
            b.extend([SHADOW_MAPS, SHADOW_MATRICES]);
        }
        if self.environment {
            b.push(ENVIRONMENT);
        }
        for (slot, on) in self.maps.iter().enumerate() {
            if *on {
                b.push(Binding::texture(1, slot as u32));
            }
        }
        if self.displaced && tessellate {
            b.push(Binding::texture(1, crate::scene::DISPLACEMENT_SLOT as u32));
        }
        b
    }

    /// Whether the pipeline binds a set 1 of material maps.
    pub fn has_map_set(&self, tessellate: bool) -> bool {
        self.maps.iter().any(|m| *m) || (self.displaced && tessellate)
    }

    pub fn name(&self) -> String {
        let mut n = self.model.name().to_string();
        if self.double_sided {
            n.push_str("+double_sided");
        }
        if self.blend {
            n.push_str("+blend");
        }
        for (on, name) in self.maps.iter().zip(["+diffuse_map", "+normal_map", "+bump_map"]) {
            if *on {
                n.push_str(name);
            }
        }
        if self.procedural {
            n.push_str("+procedural");
        }
        if self.environment {
            n.push_str("+environment");
        }
        if self.displaced {
            n.push_str("+displacement");
        }
        if self.patches {
            n.push_str("+patches");
        }
        if self.wireframe {
            n.push_str("+wireframe");
        }
        n
    }
}

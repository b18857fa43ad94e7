//! The memory layout of a struct as compiled into SPIR-V: each member's name, offset and
//! size, and the array stride where the struct is an array element. The Rust mirrors of
//! shader structs are checked against this (see `render::gpu_types`), so a field added,
//! moved or resized on one side only fails the tests, not the pictures.

use rspirv_reflect::rspirv::dr::{Module, Operand};
use rspirv_reflect::rspirv::spirv::{Decoration, Op};

#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Member {
    pub name: String,
    pub offset: u32,
    pub size: u32,
}

#[derive(Debug, Clone, PartialEq, Eq)]
pub struct StructLayout {
    pub members: Vec<Member>,
    /// The stride of an array of this struct (a storage buffer's `items[]`), if there is one.
    pub array_stride: Option<u32>,
}

impl StructLayout {
    /// The struct's size: the array stride, else the end of its last member (a block's
    /// size, as a push-constant range or uniform buffer must cover it).
    pub fn size(&self) -> u32 {
        self.array_stride.unwrap_or_else(|| self.members.last().map_or(0, |m| m.offset + m.size))
    }

    /// Compares with a Rust mirror's (name, offset, size) fields and size, both ways.
    pub fn check(&self, what: &str, rust: &[(&str, usize, usize)], rust_size: usize) -> Result<(), String> {
        let glsl: Vec<(&str, usize, usize)> = self.members.iter().map(|m| (m.name.as_str(), m.offset as usize, m.size as usize)).collect();
        if glsl != rust {
            return Err(format!("{what}: GLSL members (name, offset, size) {glsl:?}\n  differ from Rust's {rust:?}"));
        }
        if self.size() as usize != rust_size {
            return Err(format!("{what}: {} bytes in GLSL, {rust_size} in Rust", self.size()));
        }
        Ok(())
    }
}

fn word(o: Option<&Operand>) -> Option<u32> {
    match o {
        Some(Operand::IdRef(w)) | Some(Operand::LiteralBit32(w)) => Some(*w),
        _ => None,
    }
}

/// The layout of the struct (or block) named `name` in `spirv`, which must carry debug
/// names. `Err` says what is missing.
pub fn struct_layout(spirv: &[u8], name: &str) -> Result<StructLayout, String> {
    let module = rspirv_reflect::Reflection::new_from_spirv(spirv).map_err(|e| format!("not SPIR-V: {e:?}"))?.0;
    let m = &module;
    let named: Vec<u32> = m
        .debug_names
        .iter()
        .filter(|i| i.class.opcode == Op::Name && matches!(i.operands.get(1), Some(Operand::LiteralString(s)) if s == name))
        .filter_map(|i| word(i.operands.first()))
        .collect();
    // A struct copied into a local variable has an undecorated twin of the same name: the
    // one in memory is the one with offsets.
    let structs: Vec<_> = m
        .types_global_values
        .iter()
        .filter(|i| i.class.opcode == Op::TypeStruct && i.result_id.is_some_and(|id| named.contains(&id)))
        .collect();
    let ty = structs
        .iter()
        .find(|i| member_decoration(m, i.result_id.unwrap_or_default(), 0, Decoration::Offset).is_some())
        .or(structs.first())
        .ok_or_else(|| format!("no struct named {name}"))?;
    let id = ty.result_id.unwrap_or_default();
    let mut members = Vec::new();
    for (index, op) in ty.operands.iter().enumerate() {
        let member_ty = word(Some(op)).ok_or("a struct member without a type")?;
        let index = index as u32;
        let member_name = member_name(m, id, index).unwrap_or_default();
        let offset = member_decoration(m, id, index, Decoration::Offset).ok_or_else(|| format!("{name}.{member_name} has no offset"))?;
        let stride = member_decoration(m, id, index, Decoration::MatrixStride);
        let size = type_size(m, member_ty, stride).ok_or_else(|| format!("{name}.{member_name}: a type whose size is not known here"))?;
        members.push(Member { name: member_name, offset, size });
    }
    let array_stride = m
        .types_global_values
        .iter()
        .filter(|i| matches!(i.class.opcode, Op::TypeRuntimeArray | Op::TypeArray) && word(i.operands.first()) == Some(id))
        .find_map(|i| decoration(m, i.result_id?, Decoration::ArrayStride));
    Ok(StructLayout { members, array_stride })
}

fn member_name(m: &Module, ty: u32, index: u32) -> Option<String> {
    m.debug_names.iter().find_map(|i| match (i.class.opcode, word(i.operands.first()), word(i.operands.get(1)), i.operands.get(2)) {
        (Op::MemberName, Some(t), Some(n), Some(Operand::LiteralString(s))) if t == ty && n == index => Some(s.clone()),
        _ => None,
    })
}

fn member_decoration(m: &Module, ty: u32, index: u32, what: Decoration) -> Option<u32> {
    m.annotations.iter().find_map(|i| match (i.class.opcode, word(i.operands.first()), word(i.operands.get(1)), i.operands.get(2)) {
        (Op::MemberDecorate, Some(t), Some(n), Some(Operand::Decoration(d))) if t == ty && n == index && *d == what => {
            word(i.operands.get(3))
        }
        _ => None,
    })
}

fn decoration(m: &Module, id: u32, what: Decoration) -> Option<u32> {
    m.annotations.iter().find_map(|i| match (i.class.opcode, word(i.operands.first()), i.operands.get(1)) {
        (Op::Decorate, Some(t), Some(Operand::Decoration(d))) if t == id && *d == what => word(i.operands.get(2)),
        _ => None,
    })
}

/// Bytes a member of type `id` spans; `matrix_stride` for matrices.
fn type_size(m: &Module, id: u32, matrix_stride: Option<u32>) -> Option<u32> {
    let t = m.types_global_values.iter().find(|i| i.result_id == Some(id))?;
    match t.class.opcode {
        Op::TypeFloat | Op::TypeInt => Some(word(t.operands.first())? / 8),
        Op::TypeVector => Some(type_size(m, word(t.operands.first())?, None)? * word(t.operands.get(1))?),
        Op::TypeMatrix => Some(matrix_stride? * word(t.operands.get(1))?),
        Op::TypeArray => {
            let len_id = word(t.operands.get(1))?;
            let len = m.types_global_values.iter().find(|c| c.result_id == Some(len_id) && c.class.opcode == Op::Constant)?;
            Some(decoration(m, id, Decoration::ArrayStride)? * word(len.operands.first())?)
        }
        _ => None,
    }
}

/// A Rust struct's fields as (name, offset, size), for `StructLayout::check`. The list
/// must name every field: an exhaustive pattern makes a missing one a compile error.
#[cfg(test)]
macro_rules! rust_fields {
    ($t:ident { $($f:ident),* $(,)? }) => {{
        let _exhaustive = |v: $t| {
            let $t { $($f: _),* } = v;
        };
        let z: $t = bytemuck::Zeroable::zeroed();
        let fields: Vec<(&str, usize, usize)> =
            vec![$((stringify!($f), std::mem::offset_of!($t, $f), std::mem::size_of_val(&z.$f))),*];
        (fields, std::mem::size_of::<$t>())
    }};
}
#[cfg(test)]
pub(crate) use rust_fields;

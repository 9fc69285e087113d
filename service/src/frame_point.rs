//! Resolving frame references of a configuration into points of the model.

use nalgebra::Vector3;
use pfc_dynamics::feet::Sole;
pub use pfc_dynamics::FramePoint;
use pfc_dynamics::Model;
use pfc_proto::config::FrameRef;

use crate::error::ControlError;

/// Resolves a [`FrameRef`] (a frame name, or a frame plus an offset) against the model.
pub fn resolve(model: &Model, r: &FrameRef) -> Result<FramePoint, ControlError> {
    let name = r.base_name();
    let frame = model
        .frame_id(name)
        .ok_or_else(|| ControlError::UnknownFrame(name.to_string()))?;
    let offset = match r {
        FrameRef::Named(_) => Vector3::zeros(),
        FrameRef::Offset { offset, .. } => {
            if !offset.iter().all(|x| x.is_finite()) {
                return Err(ControlError::NonFinite(format!(
                    "the offset of frame '{name}'"
                )));
            }
            Vector3::from(*offset)
        }
    };
    Ok(FramePoint { frame, offset })
}

/// A sole's contact frame as a configuration names it: its frame, or its link and the
/// offset of its origin there (a sole found from collision geometry).
pub fn sole_frame(sole: &Sole) -> FrameRef {
    if sole.offset == Vector3::zeros() {
        FrameRef::Named(sole.frame_name.clone())
    } else {
        FrameRef::Offset {
            link: sole.frame_name.clone(),
            offset: sole.offset.into(),
        }
    }
}

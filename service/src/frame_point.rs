//! Resolving frame references of a configuration into points of the model.

use nalgebra::Vector3;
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

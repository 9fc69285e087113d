//! A point rigidly attached to a frame of the model: a contact point or a task frame.

use nalgebra::{DMatrix, Matrix3, Vector3};

use crate::data::Data;
use crate::frames::{frame_classical_acceleration, frame_jacobian, ReferenceFrame};
use crate::model::Model;
use crate::spatial::{Motion, Se3};

/// A frame `frame` of the model, displaced by `offset` (in that frame's axes).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FramePoint {
    /// Index of the model frame.
    pub frame: usize,
    /// Offset of the point in the frame, m.
    pub offset: Vector3<f64>,
}

impl FramePoint {
    /// The origin of frame `frame`.
    pub fn origin(frame: usize) -> Self {
        Self {
            frame,
            offset: Vector3::zeros(),
        }
    }

    /// World placement of the point (the frame's rotation, the point's position).
    ///
    /// Needs `data.o_m_i` (any forward kinematics).
    pub fn placement(&self, model: &Model, data: &Data) -> Se3 {
        let f = &model.frames[self.frame];
        let o_m_f = data.o_m_i[f.parent].compose(&f.placement);
        Se3::new(o_m_f.rotation, o_m_f.act_point(&self.offset))
    }

    /// Jacobian of the point in LOCAL_WORLD_ALIGNED (6 × nv, linear rows first) into `out`:
    /// the frame's, with `J_lin ← J_lin − [r]× J_ang`, `r = R·offset`.
    ///
    /// Needs the joint Jacobians `data.j`.
    pub fn jacobian(&self, model: &Model, data: &Data, out: &mut DMatrix<f64>) {
        frame_jacobian(
            model,
            data,
            self.frame,
            ReferenceFrame::LocalWorldAligned,
            out,
        );
        if self.offset != Vector3::zeros() {
            let r = self.world_offset(model, data);
            for c in 0..out.ncols() {
                let w = Vector3::new(out[(3, c)], out[(4, c)], out[(5, c)]);
                let dv = w.cross(&r);
                out[(0, c)] += dv.x;
                out[(1, c)] += dv.y;
                out[(2, c)] += dv.z;
            }
        }
    }

    /// Velocity of the point (linear) and angular velocity of its frame, world axes.
    ///
    /// Needs body velocities `data.v`.
    pub fn velocity(&self, model: &Model, data: &Data) -> Motion {
        let f = &model.frames[self.frame];
        let local = f.placement.act_inv_motion(&data.v[f.parent]);
        let r = data.o_m_i[f.parent].rotation * f.placement.rotation;
        let lin = r * (local.linear + local.angular.cross(&self.offset));
        Motion::new(lin, r * local.angular)
    }

    /// `J̇·q̇` of the point: its classical linear acceleration and the frame's angular
    /// acceleration with `q̈ = 0`, world axes: `a_p = a_f + α × r + ω × (ω × r)`.
    ///
    /// Needs body velocities and drift accelerations (`data.v`, `data.a` from
    /// [`crate::kinematics_for_control`]).
    pub fn drift(&self, model: &Model, data: &Data) -> Motion {
        let a = frame_classical_acceleration(
            model,
            data,
            self.frame,
            ReferenceFrame::LocalWorldAligned,
        );
        if self.offset == Vector3::zeros() {
            return a;
        }
        let r = self.world_offset(model, data);
        let w = self.velocity(model, data).angular;
        Motion::new(
            a.linear + a.angular.cross(&r) + w.cross(&w.cross(&r)),
            a.angular,
        )
    }

    fn world_offset(&self, model: &Model, data: &Data) -> Vector3<f64> {
        let f = &model.frames[self.frame];
        let rot: Matrix3<f64> = data.o_m_i[f.parent].rotation * f.placement.rotation;
        rot * self.offset
    }
}

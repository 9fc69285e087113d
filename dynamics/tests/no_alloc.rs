//! No algorithm allocates after `Data::new`: a counting global allocator proves it.

use nalgebra::{DMatrix, DVector};
use pfc_dynamics::*;
use pfc_tests::alloc::{allocations_during, CountingAllocator};
use pfc_tests::random_states::{random_q, random_vector, Rng};

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

#[test]
fn algorithms_do_not_allocate() {
    for model in [models::coman23(), pfc_tests::random_states::all_joints()] {
        let mut data = Data::new(&model);
        let mut rng = Rng::new(7);
        let q = random_q(&model, &mut rng);
        let v = random_vector(&mut rng, model.nv, 1.0);
        let a = random_vector(&mut rng, model.nv, 1.0);
        let mut jac = DMatrix::zeros(6, model.nv);
        let mut q_out = DVector::zeros(model.nq);
        let mut v_out = DVector::zeros(model.nv);
        let frame = model.frames.len() - 1;
        let n = allocations_during(|| {
            for _ in 0..3 {
                rnea(&model, &mut data, &q, &v, &a);
                nonlinear_effects(&model, &mut data, &q, &v);
                generalized_gravity(&model, &mut data, &q);
                crba(&model, &mut data, &q);
                aba(&model, &mut data, &q, &v, &a);
                forward_kinematics(&model, &mut data, &q);
                forward_kinematics_vel(&model, &mut data, &q, &v);
                forward_kinematics_acc(&model, &mut data, &q, &v, &a);
                update_frame_placements(&model, &mut data);
                compute_joint_jacobians(&model, &mut data, &q);
                for rf in [
                    ReferenceFrame::World,
                    ReferenceFrame::Local,
                    ReferenceFrame::LocalWorldAligned,
                ] {
                    frame_jacobian(&model, &data, frame, rf, &mut jac);
                    frame_velocity(&model, &data, frame, rf);
                    frame_classical_acceleration(&model, &data, frame, rf);
                }
                center_of_mass(&model, &mut data, &q, &v, &a);
                jacobian_center_of_mass(&model, &mut data, &q);
                kinematics_for_control(&model, &mut data, &q, &v);
                com_from_kinematics(&model, &mut data);
                update_com_jacobian(&model, &mut data);
                integrate(&model, &q, &v, &mut q_out);
                difference(&model, &q, &q_out, &mut v_out);
                // The simulator's factorisation, in the mass matrix's own buffer.
                crba(&model, &mut data, &q);
                tree_cholesky::factor(&mut data.m, &model.parent_dof).unwrap();
                v_out.copy_from(&v);
                tree_cholesky::solve(&data.m, &model.parent_dof, &mut v_out);
            }
        });
        assert_eq!(n, 0, "{}: the algorithms allocated {n} times", model.name);
    }
}

#[test]
fn the_counter_counts() {
    // Guard against a counter that cannot fail.
    pfc_tests::alloc::assert_the_counter_counts();
}

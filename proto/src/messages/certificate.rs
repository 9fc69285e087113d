use super::*;

/// How the supporting forces (the free part of eq. (2)) were chosen.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum QpOutcomeView {
    /// Least-norm torque (`settings.internal_forces.constrained` is false).
    #[default]
    Off,
    /// Nothing to choose (no limit row, or exactly 6 supporting rows).
    Free,
    /// The QP's optimum: every limit that the choice can change holds (a limit on a contact
    /// whose rows are all force-controlled is reported in its margins, not kept).
    Optimal,
    /// No choice meets every limit: the least-violating one (see `violation`).
    Infeasible,
    /// The QP failed: least-norm torque.
    Failed,
}

/// One supporting contact's distance from its limits.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactMargin {
    /// Contact name.
    pub contact: String,
    /// Its normal force, N (the rigid-contact prediction with this torque).
    pub normal_force: f64,
    /// `μ f_n − ‖f_t‖`, N: negative outside the friction cone.
    pub friction_margin: f64,
    /// Distance of the centre of pressure from the nearest sole edge, m (negative outside);
    /// absent without a sole or when the normal force is not positive.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cop_margin: Option<f64>,
}

/// The certificate of one torque: how exactly it realises eq. (2), and how far the supporting
/// contacts are from their limits.
///
/// ```json
/// {"force_error":0.0,"dynamics_residual":3.1e-13,"constraint_residual":2.2e-14,"base_rank":6,
///  "qp":"optimal","qp_iterations":2,"qp_active":1,"violation":0.0,
///  "contacts":[{"contact":"l_foot","normal_force":152.0,"friction_margin":121.6,"cop_margin":0.031}]}
/// ```
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Certificate {
    /// The predicted `‖f_f − f_f*‖` under rigid contacts with the torque sent, N: evaluated by
    /// the rigid-contact solve when a residual is above round-off (a clipped torque); 0
    /// otherwise, where the law is exact by construction. Absent when the solve could not be
    /// done (`J_c` without full row rank).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub force_error: Option<f64>,
    /// `‖M q̈₁ + h − J_sᵀ f_s − J_fᵀ f_f* − Sᵀτ‖` for the torque sent (N, N·m).
    pub dynamics_residual: f64,
    /// `‖J_c q̈₁ + J̇_c q̇ + K_d J_c q̇‖`: the constraint level's residual, m/s² (rad/s²).
    pub constraint_residual: f64,
    /// The rank of the supporting rows' base block `J_s[:, 0..6]` (6: the law is solvable).
    pub base_rank: u32,
    /// How the supporting forces were chosen.
    pub qp: QpOutcomeView,
    /// Active-set changes of the QP.
    #[serde(default)]
    pub qp_iterations: u32,
    /// Limits active at the QP's solution.
    #[serde(default)]
    pub qp_active: u32,
    /// The largest violation of a limit row by the chosen forces, N (0: all hold).
    #[serde(default)]
    pub violation: f64,
    /// Every contact with a supporting row, in row order.
    #[serde(default)]
    pub contacts: Vec<ContactMargin>,
}

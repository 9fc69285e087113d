//! The certificate of each torque in a recording: the supporting contacts' margins
//! (`plots/margins/<contact>/{friction_n, cop_m, normal_n}`) and the QP's choice of the
//! internal forces (`plots/qp/{violation_n, active}`).

use pfc_proto::messages::Certificate;
use rerun::{EntityPath, EntityPathPart};

use super::paths;
use super::recorder::Recorder;

impl Recorder {
    /// Logs the certificate of one diagnostics message.
    pub(super) fn certificate(&mut self, c: &Certificate) {
        for m in &c.contacts {
            let path = |what: &str| {
                EntityPath::from(vec![
                    EntityPathPart::new(paths::PLOTS),
                    EntityPathPart::new("margins"),
                    EntityPathPart::new(m.contact.as_str()),
                    EntityPathPart::new(what),
                ])
            };
            self.scalar(path("friction_n"), m.friction_margin);
            self.scalar(path("normal_n"), m.normal_force);
            if let Some(cop) = m.cop_margin {
                self.scalar(path("cop_m"), cop);
            }
        }
        let qp = |what: &str| EntityPath::from(format!("{}/{what}", paths::QP).as_str());
        self.scalar(qp("violation_n"), c.violation);
        self.scalar(qp("active"), f64::from(c.qp_active));
    }
}

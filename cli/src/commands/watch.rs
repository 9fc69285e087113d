//! `pfc watch`: live diagnostics in the terminal.

use std::time::{Duration, Instant};

use pfc_proto::messages::{encode, Certificate, Diagnostics, QpOutcomeView};

use crate::args::{block_on, NetArgs};
use pfc_client::PfcClient;

/// Arguments of `pfc watch`.
#[derive(clap::Args, Debug)]
pub struct WatchArgs {
    /// Stop after this many messages (default: until Ctrl-C).
    #[arg(long)]
    pub count: Option<u64>,
    /// Print at most this many lines per second (the service publishes faster).
    #[arg(long, default_value_t = 10.0)]
    pub rate: f64,
    /// Print every message received as one JSON line (no rate limit).
    #[arg(long)]
    pub json: bool,
    /// How to reach the service.
    #[command(flatten)]
    pub net: NetArgs,
}

/// Runs `pfc watch`.
pub fn run(args: WatchArgs) -> anyhow::Result<()> {
    let config = args.net.client_config()?;
    anyhow::ensure!(args.rate > 0.0, "--rate must be positive");
    let period = Duration::from_secs_f64(1.0 / args.rate);
    block_on(async move {
        let client = PfcClient::connect(config).await?;
        let mut stream = client.watch().await?;
        let mut seen = 0u64;
        let mut last_print: Option<Instant> = None;
        if !args.json {
            eprintln!(
                "watching {}/diagnostics (Ctrl-C to stop)",
                client.keys().prefix()
            );
        }
        loop {
            let next = tokio::select! {
                d = stream.next() => d,
                _ = tokio::signal::ctrl_c() => None,
            };
            let Some(d) = next else { break };
            seen += 1;
            match d {
                Ok(d) if args.json => println!("{}", String::from_utf8(encode(&d))?),
                Ok(d) => {
                    if last_print.is_none_or(|at| at.elapsed() >= period) {
                        last_print = Some(Instant::now());
                        println!("{}", line(&d));
                    }
                }
                Err(e) => eprintln!("pfc watch: {e}"),
            }
            if args.count.is_some_and(|n| seen >= n) {
                break;
            }
        }
        let _ = client.close().await;
        Ok(())
    })?
}

/// One line of text for a diagnostics message.
pub fn line(d: &Diagnostics) -> String {
    let tau_max = d.tau.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let mut s = format!(
        "t {:8.3} s  seq {:7}  step {:6.1} µs  |τ|max {:7.2} Nm  COM [{:+.4} {:+.4} {:+.4}]",
        d.t, d.seq, d.compute_us, tau_max, d.com[0], d.com[1], d.com[2]
    );
    if let Some(c) = d.com_target {
        let e = ((d.com[0] - c[0]).powi(2) + (d.com[1] - c[1]).powi(2)).sqrt();
        s += &format!(" (xy err {:.2} mm)", e * 1e3);
    }
    for r in d.rows.iter().filter(|r| !r.supporting) {
        s += &format!(
            "  {}[{}] f* {:.2} meas {}",
            r.contact,
            r.row,
            r.target.unwrap_or(f64::NAN),
            r.measured.map_or("-".to_string(), |m| format!("{m:.2}"))
        );
    }
    if d.clipped > 0 {
        s += &format!("  clipped {}", d.clipped);
    }
    if let Some(c) = &d.certificate {
        s += &certificate(c);
    }
    s
}

/// The certificate's part of a line: the QP's outcome, the predicted force error and the base
/// rank when they are off, and each supporting contact's margins (friction in N, CoP in mm
/// from the sole's edge).
fn certificate(c: &Certificate) -> String {
    let mut s = match c.qp {
        QpOutcomeView::Off => "  qp off".to_string(),
        QpOutcomeView::Free => "  qp free".to_string(),
        QpOutcomeView::Optimal => format!("  qp ok ({} active)", c.qp_active),
        QpOutcomeView::Infeasible => format!("  qp INFEASIBLE (violation {:.3} N)", c.violation),
        QpOutcomeView::Failed => "  qp FAILED".to_string(),
    };
    if c.base_rank < 6 {
        s += &format!("  base rank {}", c.base_rank);
    }
    if let Some(e) = c.force_error.filter(|e| *e > 1e-6) {
        s += &format!("  |f_f-f_f*| {e:.3} N");
    }
    for m in &c.contacts {
        s += &format!("  {} friction margin {:.1} N", m.contact, m.friction_margin);
        if let Some(cop) = m.cop_margin {
            s += &format!(" CoP {:.1} mm", cop * 1e3);
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_line_shows_the_certificate() {
        let d: Diagnostics = pfc_proto::messages::decode(
            br#"{"version":1,"seq":7,"t":0.007,"q":[],"tau":[1.5],"rows":[],"com":[0.0,0.0,0.5],
                "tasks":[],"compute_us":20.0,"clipped":0,
                "certificate":{"force_error":0.0,"dynamics_residual":1e-13,"constraint_residual":1e-14,
                  "base_rank":6,"qp":"optimal","qp_iterations":0,"qp_active":2,"violation":0.0,
                  "contacts":[{"contact":"l_foot","normal_force":152.0,"friction_margin":121.6,"cop_margin":0.031}]}}"#,
        )
        .unwrap();
        let s = line(&d);
        assert!(
            s.ends_with("  qp ok (2 active)  l_foot friction margin 121.6 N CoP 31.0 mm"),
            "{s}"
        );
        let mut bad = d.clone();
        let c = bad.certificate.as_mut().unwrap();
        (c.qp, c.violation, c.base_rank, c.force_error) =
            (QpOutcomeView::Infeasible, 12.5, 5, Some(0.25));
        let s = line(&bad);
        assert!(
            s.contains("qp INFEASIBLE (violation 12.500 N)  base rank 5  |f_f-f_f*| 0.250 N"),
            "{s}"
        );
    }
}

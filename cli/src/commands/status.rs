//! `pfc status`: the service's health, configuration, counters and timing.

use pfc_proto::messages::{encode, ConfigReply, RowModeView, StatusReply};

use crate::args::{block_on, NetArgs};
use pfc_client::PfcClient;

/// Arguments of `pfc status`.
#[derive(clap::Args, Debug)]
pub struct StatusArgs {
    /// Print the status as JSON (the `StatusReply` message).
    #[arg(long)]
    pub json: bool,
    /// How to reach the service.
    #[command(flatten)]
    pub net: NetArgs,
}

/// Runs `pfc status`.
pub fn run(args: StatusArgs) -> anyhow::Result<()> {
    let config = args.net.client_config()?;
    block_on(async move {
        let client = PfcClient::connect(config).await?;
        let status = client.status().await;
        let _ = client.close().await;
        let status = status?;
        if args.json {
            println!("{}", String::from_utf8(encode(&status))?);
        } else {
            print!("{}", render(&status));
        }
        Ok(())
    })?
}

/// What an accepted change prints.
pub fn print_accepted(reply: &ConfigReply, what: &str, json: bool) {
    if json {
        println!(
            "{}",
            String::from_utf8(encode(reply)).expect("JSON is UTF-8")
        );
    } else {
        let at = reply
            .t
            .map_or(String::new(), |t| format!(" at t = {t:.3} s"));
        println!(
            "accepted: {what}{at} (configuration generation {})",
            reply.generation
        );
    }
}

/// The status as text for a terminal.
pub fn render(s: &StatusReply) -> String {
    use std::fmt::Write;
    let mut o = String::new();
    let _ = writeln!(o, "{} (robot {}): {:?}", s.prefix, s.robot, s.health);
    match &s.last_state {
        Some(l) => {
            let _ = writeln!(
                o,
                "  last state: seq {} at t = {:.3} s, {:.1} ms ago{}",
                l.seq,
                l.t,
                l.age_ms,
                if s.stale {
                    format!(" (STALE: more than {} ms)", s.stale_after_ms)
                } else {
                    String::new()
                }
            );
        }
        None => {
            let _ = writeln!(o, "  no state received yet");
        }
    }
    let t = &s.timing;
    let _ = writeln!(
        o,
        "  control step: p50 {:.1} µs, p99 {:.1} µs, max {:.1} µs over {} steps",
        t.p50_us, t.p99_us, t.max_us, t.samples
    );
    let c = &s.counters;
    let _ = writeln!(
        o,
        "  states {}, torques {}, holds {}, config requests {} ({} accepted), generation {}",
        c.states, c.torques, c.holds, c.config_requests, c.config_accepted, s.generation
    );
    let r = serde_json::to_value(&s.rejected).unwrap_or_default();
    let nonzero: Vec<String> = r
        .as_object()
        .into_iter()
        .flatten()
        .filter(|(_, v)| v.as_u64().unwrap_or(0) > 0)
        .map(|(k, v)| format!("{k} {v}"))
        .collect();
    let _ = writeln!(
        o,
        "  rejected: {}",
        if nonzero.is_empty() {
            "none".to_string()
        } else {
            nonzero.join(", ")
        }
    );
    if let Some(e) = &s.last_error {
        let _ = writeln!(o, "  last error: {e}");
    }
    if let Some(cfg) = &s.config {
        for k in &cfg.contacts {
            let rows: Vec<String> = k
                .rows
                .iter()
                .map(|r| match r.mode {
                    RowModeView::Supporting => format!("{}:s", r.row),
                    RowModeView::Handover => {
                        format!("{}:h={:.2}→s", r.row, r.target.unwrap_or(f64::NAN))
                    }
                    RowModeView::Force => format!(
                        "{}:f={:.2}→{:.2}",
                        r.row,
                        r.target.unwrap_or(f64::NAN),
                        r.goal.unwrap_or(f64::NAN)
                    ),
                })
                .collect();
            let _ = writeln!(
                o,
                "  contact {} ({:?} on {}, {:?}): {}",
                k.name,
                k.kind,
                k.frame,
                k.phase,
                rows.join(" ")
            );
        }
        for p in &cfg.pending_contacts {
            let _ = writeln!(o, "  contact {p}: waiting to touch");
        }
        for (i, task) in cfg.tasks.iter().enumerate() {
            let target = task.target.map_or(String::new(), |x| {
                format!(", target [{:.4}, {:.4}, {:.4}]", x[0], x[1], x[2])
            });
            let _ = writeln!(
                o,
                "  task {i} {} ({}): Kp {}, Kd {:.2}{target}",
                task.name, task.kind, task.kp, task.kd
            );
        }
    }
    o
}

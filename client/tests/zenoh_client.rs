//! The client library against a service node over real Zenoh sessions
//! (peer mode, explicit tcp endpoints on 127.0.0.1, multicast scouting off), while a fake sim
//! keeps `coman23` standing in lock-step: changes are acknowledged or refused with a clear
//! message, status and diagnostics come through.

use std::time::Duration;

use pfc_client::{ClientConfig, ClientError, PfcClient, ZenohArgs};
use pfc_proto::config::{ContactConfig, ContactKind, ForceGains, ForceRow, FrameRef};
use pfc_proto::messages::*;
use pfc_service::node::{self, NodeConfig};
use pfc_tests::fake_sim::*;
use pfc_tests::loopback::*;

const PREFIX: &str = "pfc/coman23";

/// A service node and a sim stepping it until stopped.
struct Rig {
    node: node::Node,
    sim: Standing,
}

impl Rig {
    async fn start(port: u16) -> Self {
        let mut config = NodeConfig::new(pfc_dynamics::models::coman23(), node::default_stack());
        config.zenoh = pfc_service::node::ZenohArgs {
            listen: vec![ep(port)],
            ..Default::default()
        };
        let node = node::start(config).await.unwrap();
        let sim = Standing::start(PREFIX, &ep(port)).await;
        Self { node, sim }
    }

    async fn stop(self) -> u64 {
        let steps = self.sim.stop().await;
        self.node.close().await;
        steps
    }
}

fn client_config(port: u16) -> ClientConfig {
    let mut c = ClientConfig::for_robot("coman23");
    c.zenoh = ZenohArgs {
        connect: vec![ep(port)],
        ..ZenohArgs::default()
    };
    c
}

fn rejected(r: Result<ConfigReply, ClientError>, words: &str) {
    match r {
        Err(ClientError::Rejected(reply)) => {
            let e = reply.error.as_deref().unwrap();
            assert!(e.contains(words), "'{e}' should say '{words}'");
            assert!(e.contains("the previous configuration is kept"));
        }
        other => panic!("expected a refusal saying '{words}', got {other:?}"),
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_library_changes_the_running_controller() {
    let port = 27501;
    let rig = Rig::start(port).await;
    let client = PfcClient::connect(client_config(port)).await.unwrap();

    let r = client.set_force("r_foot", 2, 140.0, 0.5).await.unwrap();
    assert!(r.accepted && r.id == Some(1) && r.generation == 1, "{r:?}");
    rejected(
        client.set_force("nope", 0, 1.0, 0.0).await,
        "unknown contact 'nope'",
    );
    rejected(
        client.set_force("r_foot", 2, 1e4, 0.0).await,
        "beyond the limit 500",
    );
    client.support_row("r_foot", 2).await.unwrap();
    client.set_com([0.0, 0.01, 0.5], 1.0, None).await.unwrap();
    rejected(
        client.set_com([0.0, 0.01, 0.5], 1.0, Some("nope")).await,
        "unknown task 'nope'",
    );
    client.set_gains("com", 80.0, None, 0.2).await.unwrap();
    rejected(
        client.set_gains("com", -1.0, None, 0.2).await,
        "kp of task 'com': -1 (gains must not be negative)",
    );
    let force_gains = |kp: f64, ki: f64| ForceGains { kp, ki };
    client
        .set_force_gains("r_foot", force_gains(0.2, 100.0))
        .await
        .unwrap();
    rejected(
        client
            .set_force_gains("r_foot", force_gains(0.2, 1e4))
            .await,
        "beyond the limit 200 (settings.max_force_ki)",
    );
    let hand = ContactConfig {
        name: "r_hand".into(),
        frame: FrameRef::Named("r_hand".into()),
        kind: ContactKind::Point,
        directions: None,
        normal: Some([0.0, 1.0, 0.0]),
        force_control: vec![ForceRow {
            row: 0,
            target: 20.0,
        }],
        force_gains: None,
        limits: Default::default(),
    };
    client
        .add_contact(hand.clone(), 1.0, None, false)
        .await
        .unwrap();
    rejected(
        client.add_contact(hand, 1.0, None, false).await,
        "the name 'r_hand' is used twice",
    );
    rejected(
        client.remove_contact("nope", 1.0).await,
        "unknown contact 'nope'",
    );

    let st = client.status().await.unwrap();
    assert_eq!(st.health, Health::Ok);
    let cfg = st.config.unwrap();
    assert_eq!(cfg.pending_contacts, vec!["r_hand".to_string()]);
    // Back to supporting, through a handover of the force it held.
    assert!(matches!(
        cfg.contacts[1].rows[2].mode,
        RowModeView::Supporting | RowModeView::Handover
    ));
    assert_eq!(cfg.tasks[0].target.unwrap()[1], 0.01);
    assert_eq!(st.counters.config_accepted, 6);
    assert_eq!(st.rejected.config_refused, 7);

    let mut watch = client.watch().await.unwrap();
    for _ in 0..3 {
        let d = tokio::time::timeout(Duration::from_secs(3), watch.next())
            .await
            .expect("diagnostics within 3 s")
            .unwrap()
            .unwrap();
        assert_eq!(d.rows.len(), 12);
        assert!(d.tau.iter().all(|x| x.is_finite()));
    }
    client.close().await.unwrap();
    assert!(rig.stop().await > 10);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn connecting_without_a_service_says_so() {
    let mut c = client_config(27509);
    c.wait_for_service = Duration::from_millis(300);
    let e = PfcClient::connect(c).await.err().expect("no service there");
    let text = e.to_string();
    assert!(
        text.contains("no pfc-service is alive under 'pfc/coman23'"),
        "{text}"
    );
}

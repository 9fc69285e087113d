//! Zenoh on loopback (feature `zenoh`): session configurations with explicit tcp endpoints on
//! 127.0.0.1 and multicast scouting off, so that tests running at once never find each other,
//! and the raw queries the tests make.

use std::time::{Duration, Instant};

use zenoh::Wait;

pub use crate::procs::{endpoint as ep, free_port};

/// `mode` with multicast scouting off.
fn base(mode: &str) -> zenoh::Config {
    let mut c = zenoh::Config::default();
    c.insert_json5("mode", &format!("\"{mode}\"")).unwrap();
    c.insert_json5("scouting/multicast/enabled", "false")
        .unwrap();
    c
}

fn endpoints(list: &[String]) -> String {
    serde_json::to_string(list).unwrap()
}

/// Peer mode listening on `listen` and connecting to `connect` (both set, even when empty),
/// multicast scouting off.
pub fn peer(listen: &[String], connect: &[String]) -> zenoh::Config {
    let mut c = base("peer");
    c.insert_json5("listen/endpoints", &endpoints(listen))
        .unwrap();
    c.insert_json5("connect/endpoints", &endpoints(connect))
        .unwrap();
    c
}

/// Client mode connecting to `connect`, multicast scouting off, nothing else set (no
/// credentials).
pub fn client(connect: &[String]) -> zenoh::Config {
    let mut c = base("client");
    c.insert_json5("connect/endpoints", &endpoints(connect))
        .unwrap();
    c
}

/// A client-mode session to `endpoint`, configured the way the pfc programs configure theirs
/// ([`pfc_net::ZenohArgs`]).
pub fn session_to(endpoint: &str) -> zenoh::Session {
    let args = pfc_net::ZenohArgs {
        mode: Some(pfc_net::Mode::Client),
        connect: vec![endpoint.to_string()],
        ..pfc_net::ZenohArgs::default()
    };
    zenoh::open(args.build().unwrap()).wait().unwrap()
}

/// A query on `key` and its first reply's payload as text (panics after 3 s).
pub async fn query(session: &zenoh::Session, key: &str, payload: Vec<u8>) -> String {
    let replies = session
        .get(key)
        .payload(payload)
        .timeout(Duration::from_secs(3))
        .await
        .unwrap();
    let reply = replies
        .recv_async()
        .await
        .unwrap_or_else(|_| panic!("no reply on {key}"));
    let sample = reply.result().expect("an ok reply");
    String::from_utf8(sample.payload().to_bytes().into_owned()).unwrap()
}

/// Waits (up to 5 s) until a liveliness token on `key` is visible.
pub async fn wait_alive(session: &zenoh::Session, key: &str) {
    let deadline = Instant::now() + Duration::from_secs(5);
    while Instant::now() < deadline {
        let replies = session
            .liveliness()
            .get(key)
            .timeout(Duration::from_millis(300))
            .await
            .unwrap();
        if let Ok(r) = replies.recv_async().await {
            if r.result().is_ok() {
                return;
            }
        }
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    panic!("no liveliness token on {key}");
}

/// Waits (up to 10 s) until `session` sees a subscriber on each key a recording counts
/// (scene, traces, diagnostics, events): a put made before a remote subscription has reached the
/// publishing session goes nowhere (seen once in CI: the first 37 of 5064 messages missing).
pub async fn wait_for_subscribers(session: &zenoh::Session, keys: &pfc_proto::keys::Keys) {
    for key in [
        keys.scene(),
        keys.trace(),
        keys.diagnostics(),
        keys.events(),
    ] {
        let publisher = session.declare_publisher(key.clone()).await.unwrap();
        let end = Instant::now() + Duration::from_secs(10);
        while !publisher
            .matching_status()
            .await
            .is_ok_and(|m| m.matching())
        {
            assert!(Instant::now() < end, "no subscriber on {key} after 10 s");
            tokio::time::sleep(Duration::from_millis(10)).await;
        }
        publisher.undeclare().await.unwrap();
    }
}

/// Waits until `f()` holds, up to `timeout`.
pub async fn wait_for(timeout: Duration, mut f: impl FnMut() -> bool) -> bool {
    let end = Instant::now() + timeout;
    while Instant::now() < end {
        if f() {
            return true;
        }
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    f()
}

//! Criterion benchmark of Zenoh's own round trip on this machine: the floor under pfc's
//! state → torque round trip. Two peer sessions in one process (as `pfc demo` runs the service
//! and the sim), one echoing in its subscriber's callback what the other publishes, with
//! pfc's publisher settings (express, real-time priority, blocking congestion control) and a
//! 1.5 kB payload (a `coman23` state's JSON size), over:
//!
//! - `tcp`: loopback tcp (`tcp/127.0.0.1:PORT`), what `pfc demo` uses;
//! - `unixsock`: a unix socket (`unixsock-stream/PATH`), for one host;
//! - `tcp_lowlatency`: tcp with zenoh's low-latency transport (`transport/unicast/lowlatency`,
//!   QoS off).
//!
//! `cargo bench -p pfc-net --bench round_trip`

use std::sync::mpsc::{sync_channel, Receiver};
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};
use zenoh::pubsub::Publisher;
use zenoh::qos::{CongestionControl, Priority};
use zenoh::Wait;

fn config(listen: Option<&str>, connect: Option<&str>, lowlatency: bool) -> zenoh::Config {
    let mut c = zenoh::Config::default();
    let mut set = |k: &str, v: String| c.insert_json5(k, &v).unwrap();
    set("scouting/multicast/enabled", "false".into());
    if let Some(l) = listen {
        set("listen/endpoints", format!("[\"{l}\"]"));
    }
    if let Some(e) = connect {
        set("connect/endpoints", format!("[\"{e}\"]"));
    }
    if lowlatency {
        set("transport/unicast/lowlatency", "true".into());
        set("transport/unicast/qos/enabled", "false".into());
    }
    c
}

/// The echoing session, the pinging one, its publisher and the channel of the echoes.
struct Pair {
    _echo: zenoh::Session,
    ping: zenoh::Session,
    publisher: Publisher<'static>,
    echoes: Receiver<()>,
}

fn publisher(s: &zenoh::Session, key: &'static str) -> Publisher<'static> {
    s.declare_publisher(key)
        .congestion_control(CongestionControl::Block)
        .priority(Priority::RealTime)
        .express(true)
        .wait()
        .unwrap()
}

fn pair(endpoint: &str, lowlatency: bool) -> Pair {
    let echo = zenoh::open(config(Some(endpoint), None, lowlatency))
        .wait()
        .unwrap();
    let ping = zenoh::open(config(None, Some(endpoint), lowlatency))
        .wait()
        .unwrap();
    let back = publisher(&echo, "bench/pong");
    echo.declare_subscriber("bench/ping")
        .callback(move |s| {
            let _ = back.put(s.payload().to_bytes().into_owned()).wait();
        })
        .background()
        .wait()
        .unwrap();
    let (tx, echoes) = sync_channel(16);
    ping.declare_subscriber("bench/pong")
        .callback(move |_| {
            let _ = tx.try_send(());
        })
        .background()
        .wait()
        .unwrap();
    let publisher = publisher(&ping, "bench/ping");
    // Until both sides see each other's subscribers.
    let payload = vec![b'x'; 1500];
    while {
        publisher.put(payload.clone()).wait().unwrap();
        echoes.recv_timeout(Duration::from_millis(100)).is_err()
    } {}
    Pair {
        _echo: echo,
        ping,
        publisher,
        echoes,
    }
}

fn round_trip(c: &mut Criterion) {
    let free_port = || {
        std::net::TcpListener::bind("127.0.0.1:0")
            .unwrap()
            .local_addr()
            .unwrap()
            .port()
    };
    let sock = std::env::temp_dir().join(format!("pfc-bench-{}.sock", std::process::id()));
    let _ = std::fs::remove_file(&sock);
    let cases = [
        ("tcp", format!("tcp/127.0.0.1:{}", free_port()), false),
        (
            "unixsock",
            format!("unixsock-stream/{}", sock.display()),
            false,
        ),
        (
            "tcp_lowlatency",
            format!("tcp/127.0.0.1:{}", free_port()),
            true,
        ),
    ];
    let payload = vec![b'x'; 1500];
    let mut g = c.benchmark_group("zenoh_round_trip_1500B");
    for (name, endpoint, lowlatency) in cases {
        let p = pair(&endpoint, lowlatency);
        g.bench_function(name, |b| {
            b.iter(|| {
                p.publisher.put(payload.clone()).wait().unwrap();
                p.echoes.recv_timeout(Duration::from_secs(1)).unwrap();
            })
        });
        let _ = p.ping.close().wait();
    }
    g.finish();
    let _ = std::fs::remove_file(&sock);
}

criterion_group!(benches, round_trip);
criterion_main!(benches);

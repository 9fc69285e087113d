//! A fault-injecting tcp relay, for tests of what a Zenoh session survives on a bad network
//! (`tc netem` is not available on these machines).
//!
//! [`Relay::start`] listens on a free port of 127.0.0.1 and forwards every connection it
//! accepts to a target address (a Zenoh endpoint), byte for byte, in both directions. While
//! it runs, a test can
//! - add a delay to every chunk forwarded ([`Relay::set_delay`], per direction with
//!   [`Relay::set_delay_dir`]),
//! - stall a direction ([`Relay::set_stall`]): nothing is forwarded, bytes pile up and go
//!   through, in order, when the stall ends (a session's keep-alive lease is 10 s),
//! - cut every connection ([`Relay::cut`]: both sockets shut down, what was in flight is lost),
//! - refuse new connections for a while ([`Relay::set_down`]: accepted and closed at once).
//!
//! Everything runs on plain threads: two pumps per connection (a reader timestamps each
//! chunk, a writer sends it when its delay is over).

use std::net::{Shutdown, SocketAddr, TcpListener, TcpStream};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc::{channel, Receiver, RecvTimeoutError};
use std::sync::{Arc, Mutex};
use std::thread;
use std::time::{Duration, Instant};

/// A direction through the relay.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Dir {
    /// From the side that connected to the relay to the target.
    Up,
    /// From the target back.
    Down,
}

#[derive(Default)]
struct Knobs {
    delay_us: AtomicU64,
    stalled: AtomicBool,
}

#[derive(Default)]
struct Shared {
    /// Up, Down.
    knobs: [Knobs; 2],
    down: AtomicBool,
    stop: AtomicBool,
    accepted: AtomicU64,
    refused: AtomicU64,
    cuts: AtomicU64,
    forwarded: [AtomicU64; 2],
    /// Both sockets of every live connection (clones, to shut them down).
    conns: Mutex<Vec<(u64, TcpStream, TcpStream)>>,
}

impl Shared {
    fn knobs(&self, dir: Dir) -> &Knobs {
        &self.knobs[dir as usize]
    }
}

/// What the relay did so far.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RelayStats {
    /// Connections accepted and forwarded.
    pub accepted: u64,
    /// Connections closed at once while the relay was down (or the target refused).
    pub refused: u64,
    /// Connections cut by [`Relay::cut`].
    pub cut: u64,
    /// Bytes forwarded up and down.
    pub bytes_up: u64,
    /// Bytes forwarded down.
    pub bytes_down: u64,
}

/// A running relay; dropping it stops it and closes its connections.
pub struct Relay {
    port: u16,
    shared: Arc<Shared>,
    accept: Option<thread::JoinHandle<()>>,
}

impl Relay {
    /// Listens on a free port of 127.0.0.1, forwarding to `target`.
    ///
    /// # Panics
    /// If no port can be bound.
    pub fn start(target: SocketAddr) -> Relay {
        let listener = TcpListener::bind("127.0.0.1:0").expect("a free port for the relay");
        let port = listener.local_addr().expect("the relay's address").port();
        let shared = Arc::new(Shared::default());
        let accept = {
            let shared = shared.clone();
            thread::Builder::new()
                .name(format!("relay-{port}"))
                .spawn(move || accept_loop(listener, target, shared))
                .expect("the relay's thread")
        };
        Relay {
            port,
            shared,
            accept: Some(accept),
        }
    }

    /// The same, to `127.0.0.1:target_port`.
    pub fn to_port(target_port: u16) -> Relay {
        Self::start(SocketAddr::from(([127, 0, 0, 1], target_port)))
    }

    /// The port it listens on.
    pub fn port(&self) -> u16 {
        self.port
    }

    /// `tcp/127.0.0.1:<port>`: the endpoint to connect a session to.
    pub fn endpoint(&self) -> String {
        format!("tcp/127.0.0.1:{}", self.port)
    }

    /// Adds `delay` to every chunk forwarded from now on, both ways.
    pub fn set_delay(&self, delay: Duration) {
        self.set_delay_dir(Dir::Up, delay);
        self.set_delay_dir(Dir::Down, delay);
    }

    /// Adds `delay` to every chunk forwarded from now on in `dir`.
    pub fn set_delay_dir(&self, dir: Dir, delay: Duration) {
        self.shared
            .knobs(dir)
            .delay_us
            .store(delay.as_micros() as u64, Ordering::Relaxed);
    }

    /// Stops (`true`) or resumes (`false`) forwarding in `dir`; what comes meanwhile waits.
    pub fn set_stall(&self, dir: Dir, stalled: bool) {
        self.shared
            .knobs(dir)
            .stalled
            .store(stalled, Ordering::Relaxed);
    }

    /// While `down`, new connections are accepted and closed at once.
    pub fn set_down(&self, down: bool) {
        self.shared.down.store(down, Ordering::Relaxed);
    }

    /// Cuts every live connection (both sockets shut down); returns how many.
    pub fn cut(&self) -> usize {
        let conns = std::mem::take(&mut *self.shared.conns.lock().expect("relay lock"));
        for (_, a, b) in &conns {
            let _ = a.shutdown(Shutdown::Both);
            let _ = b.shutdown(Shutdown::Both);
        }
        self.shared
            .cuts
            .fetch_add(conns.len() as u64, Ordering::Relaxed);
        conns.len()
    }

    /// Connections live now.
    pub fn live(&self) -> usize {
        self.shared.conns.lock().expect("relay lock").len()
    }

    /// What it did so far.
    pub fn stats(&self) -> RelayStats {
        let s = &self.shared;
        RelayStats {
            accepted: s.accepted.load(Ordering::Relaxed),
            refused: s.refused.load(Ordering::Relaxed),
            cut: s.cuts.load(Ordering::Relaxed),
            bytes_up: s.forwarded[0].load(Ordering::Relaxed),
            bytes_down: s.forwarded[1].load(Ordering::Relaxed),
        }
    }
}

impl Drop for Relay {
    fn drop(&mut self) {
        self.shared.stop.store(true, Ordering::Relaxed);
        // Wake the accept loop.
        let _ = TcpStream::connect(("127.0.0.1", self.port));
        if let Some(t) = self.accept.take() {
            let _ = t.join();
        }
        self.cut();
    }
}

fn accept_loop(listener: TcpListener, target: SocketAddr, shared: Arc<Shared>) {
    for client in listener.incoming() {
        if shared.stop.load(Ordering::Relaxed) {
            return;
        }
        let Ok(client) = client else { continue };
        if shared.down.load(Ordering::Relaxed) {
            shared.refused.fetch_add(1, Ordering::Relaxed);
            let _ = client.shutdown(Shutdown::Both);
            continue;
        }
        let Ok(server) = TcpStream::connect_timeout(&target, Duration::from_secs(1)) else {
            shared.refused.fetch_add(1, Ordering::Relaxed);
            let _ = client.shutdown(Shutdown::Both);
            continue;
        };
        let _ = client.set_nodelay(true);
        let _ = server.set_nodelay(true);
        let (Ok(c2), Ok(s2)) = (client.try_clone(), server.try_clone()) else {
            continue;
        };
        let id = shared.accepted.fetch_add(1, Ordering::Relaxed);
        if let (Ok(c3), Ok(s3)) = (client.try_clone(), server.try_clone()) {
            shared.conns.lock().expect("relay lock").push((id, c3, s3));
        }
        pump(client, s2, Dir::Up, id, shared.clone());
        pump(server, c2, Dir::Down, id, shared.clone());
    }
}

/// Forwards `from` → `to` in `dir`: a reader thread and a writer thread.
fn pump(mut from: TcpStream, to: TcpStream, dir: Dir, id: u64, shared: Arc<Shared>) {
    let (tx, rx) = channel::<(Instant, Vec<u8>)>();
    // The writer flushes what is queued when the reader ends, then shuts the connection.
    let reader = move || {
        use std::io::Read;
        let mut buf = vec![0u8; 64 * 1024];
        while let Ok(n @ 1..) = from.read(&mut buf) {
            if tx.send((Instant::now(), buf[..n].to_vec())).is_err() {
                break;
            }
        }
    };
    let writer = move || {
        write_loop(rx, to, dir, &shared);
        let mut conns = shared.conns.lock().expect("relay lock");
        conns.retain(|(i, _, _)| *i != id);
    };
    let _ = thread::Builder::new()
        .name(format!("relay-{dir:?}-r"))
        .spawn(reader);
    let _ = thread::Builder::new()
        .name(format!("relay-{dir:?}-w"))
        .spawn(writer);
}

fn write_loop(rx: Receiver<(Instant, Vec<u8>)>, mut to: TcpStream, dir: Dir, shared: &Shared) {
    use std::io::Write;
    let knobs = shared.knobs(dir);
    loop {
        let (at, bytes) = match rx.recv_timeout(Duration::from_millis(100)) {
            Ok(x) => x,
            Err(RecvTimeoutError::Timeout) => {
                if shared.stop.load(Ordering::Relaxed) {
                    break;
                }
                continue;
            }
            Err(RecvTimeoutError::Disconnected) => break,
        };
        // The delay in force when the chunk arrived (read now: close enough, and in order).
        let due = at + Duration::from_micros(knobs.delay_us.load(Ordering::Relaxed));
        loop {
            if shared.stop.load(Ordering::Relaxed) {
                return;
            }
            if knobs.stalled.load(Ordering::Relaxed) {
                thread::sleep(Duration::from_millis(1));
                continue;
            }
            match due.checked_duration_since(Instant::now()) {
                Some(wait) if !wait.is_zero() => thread::sleep(wait.min(Duration::from_millis(1))),
                _ => break,
            }
        }
        if to.write_all(&bytes).is_err() {
            break;
        }
        shared.forwarded[dir as usize].fetch_add(bytes.len() as u64, Ordering::Relaxed);
    }
    let _ = to.shutdown(Shutdown::Both);
}

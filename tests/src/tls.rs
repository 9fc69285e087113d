//! Certificates for the TLS deployment (`deploy/zenoh/router-tls.json5`, `client-tls.json5`),
//! made at test time by the committed `scripts/tls/gen_certs.sh` (the openssl CLI), and the
//! `--cfg` overrides that point those files at them.

use std::path::{Path, PathBuf};
use std::process::Command;

/// The repository's `scripts/tls/gen_certs.sh`.
pub fn gen_certs_script() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../scripts/tls/gen_certs.sh")
}

/// `tls/127.0.0.1:<port>`.
pub fn endpoint(port: u16) -> String {
    format!("tls/127.0.0.1:{port}")
}

/// A CA of its own, the router's certificate and one client certificate per user (the user
/// its common name), in a fresh directory removed on drop.
pub struct Certs {
    /// The directory `gen_certs.sh` wrote.
    pub dir: PathBuf,
}

impl Certs {
    /// Runs `gen_certs.sh` for `users` into a fresh directory under the temporary directory,
    /// named by `tag` and the process id.
    ///
    /// # Panics
    /// If the script fails, with its output, or a file is missing.
    pub fn generate(tag: &str, users: &[&str]) -> Self {
        let dir = std::env::temp_dir().join(format!("pfc-tls-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let out = Command::new("bash")
            .arg(gen_certs_script())
            .arg(&dir)
            .args(users)
            .output()
            .expect("running scripts/tls/gen_certs.sh");
        assert!(
            out.status.success(),
            "gen_certs.sh failed: {}\n{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
        let certs = Self { dir };
        for name in ["ca", "router"].iter().chain(users) {
            for ext in ["pem", "key"] {
                let f = certs.file(&format!("{name}.{ext}"));
                assert!(f.is_file(), "gen_certs.sh did not write {}", f.display());
            }
        }
        certs
    }

    /// `<dir>/<name>`.
    pub fn file(&self, name: &str) -> PathBuf {
        self.dir.join(name)
    }

    /// The `--cfg` overrides of `deploy/zenoh/router-tls.json5`: this CA, the router's
    /// certificate and key.
    pub fn router_cfg(&self) -> Vec<String> {
        vec![
            path_cfg("root_ca_certificate", &self.file("ca.pem")),
            path_cfg("listen_certificate", &self.file("router.pem")),
            path_cfg("listen_private_key", &self.file("router.key")),
        ]
    }

    /// The `--cfg` overrides of `deploy/zenoh/client-tls.json5` for `user`: this CA, the
    /// user's certificate and key.
    pub fn client_cfg(&self, user: &str) -> Vec<String> {
        client_cfg_across(self, self, user)
    }
}

/// The `--cfg` overrides of `deploy/zenoh/client-tls.json5` for a client that trusts the CA
/// of `trusted` and presents the certificate and key of `user` made by `issuer` (another set
/// than `trusted`, for the tests of what is refused).
pub fn client_cfg_across(trusted: &Certs, issuer: &Certs, user: &str) -> Vec<String> {
    vec![
        path_cfg("root_ca_certificate", &trusted.file("ca.pem")),
        path_cfg("connect_certificate", &issuer.file(&format!("{user}.pem"))),
        path_cfg("connect_private_key", &issuer.file(&format!("{user}.key"))),
    ]
}

impl Drop for Certs {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

/// `transport/link/tls/<key>:"<path>"`.
pub fn path_cfg(key: &str, path: &Path) -> String {
    format!(
        "transport/link/tls/{key}:{}",
        // A JSON string is JSON5.
        json_string(&path.to_string_lossy())
    )
}

fn json_string(s: &str) -> String {
    let mut out = String::from('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            c if (c as u32) < 0x20 => out.push_str(&format!("\\u{:04x}", c as u32)),
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

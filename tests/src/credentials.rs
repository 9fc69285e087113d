//! The deployment's files and test credentials for them: `deploy/zenoh/` of the repository,
//! and a dictionary of random passwords for its four users (`service`, `sim`, `operator`,
//! `observer`), written to a fresh directory.

use std::path::PathBuf;

/// A file of the repository's `deploy/zenoh/`.
pub fn deploy(file: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../deploy/zenoh")
        .join(file)
}

/// A dictionary file of random passwords for the four users, in a fresh directory.
pub struct Credentials {
    /// The dictionary file (`user:password` lines), for the router's `usrpwd` plugin.
    pub dictionary: PathBuf,
    passwords: Vec<(&'static str, String)>,
}

impl Credentials {
    /// New passwords, written under the temporary directory in a directory named by `tag`
    /// and the process id.
    pub fn new(tag: &str) -> Self {
        let dir = std::env::temp_dir().join(format!("pfc-acl-{tag}-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let seed = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .unwrap()
            .as_nanos() as u64
            ^ u64::from(std::process::id());
        let mut rng = crate::rng::SplitMix64(seed);
        let passwords: Vec<_> = ["service", "sim", "operator", "observer"]
            .into_iter()
            .map(|u| (u, format!("{:016x}{:016x}", rng.next_u64(), rng.next_u64())))
            .collect();
        let text: String = passwords
            .iter()
            .map(|(u, p)| format!("{u}:{p}\n"))
            .collect();
        let dictionary = dir.join("credentials.txt");
        std::fs::write(&dictionary, text).unwrap();
        Self {
            dictionary,
            passwords,
        }
    }

    /// The password of `user`.
    ///
    /// # Panics
    /// If `user` is not one of the four.
    pub fn password(&self, user: &str) -> &str {
        &self.passwords.iter().find(|(u, _)| *u == user).unwrap().1
    }
}

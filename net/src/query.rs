//! One query and its first reply, and a configuration request answered by its reply, in the
//! two forms the participants need: blocking (the sim's own thread, zenoh's `Wait`) and async
//! (the clients, on tokio).

use std::time::Duration;

use pfc_proto::keys::Keys;
use pfc_proto::messages::{decode, encode, ConfigReply, ConfigRequest, DecodeError};
use zenoh::Wait;

/// Why a query got no usable answer.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum QueryError {
    /// Zenoh could not send the query (the session closed, a key refused).
    #[error("zenoh: sending the query on {key}: {message}")]
    Zenoh {
        /// The key queried.
        key: String,
        /// Zenoh's words.
        message: String,
    },
    /// No reply in time.
    #[error("no reply on {key} within {:.1} s", .timeout.as_secs_f64())]
    Timeout {
        /// The key queried.
        key: String,
        /// The timeout.
        timeout: Duration,
    },
    /// An error reply from the queryable (zenoh's access control answers so, too).
    #[error("error reply on {key}: {message}")]
    ErrorReply {
        /// The key queried.
        key: String,
        /// Its payload, as text.
        message: String,
    },
    /// A reply that does not decode.
    #[error("bad reply: {0}")]
    Decode(#[from] DecodeError),
}

fn first_reply(
    key: &str,
    timeout: Duration,
    reply: Result<zenoh::query::Reply, impl Sized>,
) -> Result<Vec<u8>, QueryError> {
    match reply {
        Ok(reply) => match reply.result() {
            Ok(sample) => Ok(sample.payload().to_bytes().into_owned()),
            Err(e) => Err(QueryError::ErrorReply {
                key: key.to_string(),
                message: String::from_utf8_lossy(&e.payload().to_bytes()).into_owned(),
            }),
        },
        Err(_) => Err(QueryError::Timeout {
            key: key.to_string(),
            timeout,
        }),
    }
}

fn send_error(key: &str) -> impl Fn(zenoh::Error) -> QueryError + '_ {
    move |e| QueryError::Zenoh {
        key: key.to_string(),
        message: e.to_string(),
    }
}

/// Sends a query with `payload` on `key` and returns its first reply's payload, blocking the
/// calling thread (not for a tokio task: use [`query_async`] there).
pub fn query(
    session: &zenoh::Session,
    key: &str,
    payload: Vec<u8>,
    timeout: Duration,
) -> Result<Vec<u8>, QueryError> {
    let replies = session
        .get(key)
        .payload(payload)
        .timeout(timeout)
        .wait()
        .map_err(send_error(key))?;
    first_reply(key, timeout, replies.recv())
}

/// [`query`], async.
pub async fn query_async(
    session: &zenoh::Session,
    key: &str,
    payload: Vec<u8>,
    timeout: Duration,
) -> Result<Vec<u8>, QueryError> {
    let replies = session
        .get(key)
        .payload(payload)
        .timeout(timeout)
        .await
        .map_err(send_error(key))?;
    first_reply(key, timeout, replies.recv_async().await)
}

/// Sends `request` on `<prefix>/config` and returns the service's reply, accepted or not
/// (look at [`ConfigReply::accepted`]), blocking the calling thread.
pub fn config_request(
    session: &zenoh::Session,
    keys: &Keys,
    request: &ConfigRequest,
    timeout: Duration,
) -> Result<ConfigReply, QueryError> {
    let bytes = query(session, &keys.config(), encode(request), timeout)?;
    Ok(decode(&bytes)?)
}

/// [`config_request`], async.
pub async fn config_request_async(
    session: &zenoh::Session,
    keys: &Keys,
    request: &ConfigRequest,
    timeout: Duration,
) -> Result<ConfigReply, QueryError> {
    let bytes = query_async(session, &keys.config(), encode(request), timeout).await?;
    Ok(decode(&bytes)?)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ZenohArgs;
    use pfc_proto::messages::PROTOCOL_VERSION;

    fn free_port() -> u16 {
        std::net::TcpListener::bind("127.0.0.1:0")
            .unwrap()
            .local_addr()
            .unwrap()
            .port()
    }

    fn request(id: u64) -> ConfigRequest {
        ConfigRequest {
            version: PROTOCOL_VERSION,
            client: "t".into(),
            id,
            changes: vec![],
            t: None,
            token: None,
        }
    }

    /// A queryable answering each request with its id echoed, accepted when the id is odd;
    /// the blocking and the async helper both see the reply, and a key nobody serves times out.
    #[test]
    fn blocking_and_async_requests() {
        let address = format!("127.0.0.1:{}", free_port());
        let server = zenoh::open(ZenohArgs::tcp(&[&address], &[]).build().unwrap())
            .wait()
            .unwrap();
        let keys = Keys::new("pfc/net-test").unwrap();
        let key = keys.config();
        server
            .declare_queryable(&key)
            .callback(move |q| {
                let req: ConfigRequest =
                    decode(&q.payload().unwrap().to_bytes()).expect("a request");
                let reply = ConfigReply {
                    version: PROTOCOL_VERSION,
                    client: Some(req.client),
                    id: Some(req.id),
                    accepted: req.id % 2 == 1,
                    kind: None,
                    failed_change: None,
                    error: None,
                    t: None,
                    generation: req.id,
                };
                q.reply(q.key_expr().clone(), encode(&reply))
                    .wait()
                    .unwrap();
            })
            .background()
            .wait()
            .unwrap();
        let client = zenoh::open(ZenohArgs::tcp(&[], &[&address]).build().unwrap())
            .wait()
            .unwrap();
        let timeout = Duration::from_secs(3);
        // The queryable's declaration may take a moment to reach the client.
        let mut reply = None;
        for _ in 0..100 {
            match config_request(&client, &keys, &request(1), timeout) {
                Ok(r) => {
                    reply = Some(r);
                    break;
                }
                Err(QueryError::Timeout { .. }) => {}
                Err(e) => panic!("{e}"),
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        let reply = reply.expect("a reply");
        assert!(reply.accepted);
        assert_eq!(reply.id, Some(1));
        let rt = tokio::runtime::Builder::new_current_thread()
            .enable_all()
            .build()
            .unwrap();
        let reply = rt
            .block_on(config_request_async(&client, &keys, &request(2), timeout))
            .unwrap();
        assert!(!reply.accepted);
        assert_eq!(reply.generation, 2);
        let other = Keys::new("pfc/nobody").unwrap();
        let short = Duration::from_millis(200);
        let e = config_request(&client, &other, &request(3), short).unwrap_err();
        assert!(matches!(e, QueryError::Timeout { .. }), "{e}");
        assert_eq!(e.to_string(), "no reply on pfc/nobody/config within 0.2 s");
        let e = rt
            .block_on(config_request_async(&client, &other, &request(4), short))
            .unwrap_err();
        assert!(matches!(e, QueryError::Timeout { .. }), "{e}");
        client.close().wait().unwrap();
        server.close().wait().unwrap();
    }
}

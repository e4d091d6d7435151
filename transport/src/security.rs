//! zenoh security from `[transport.zenoh.security]`: TLS (optionally mutual), user/password
//! authentication, and access rules generated from the run's key space.
//!
//! Every process is a zenoh *user* ([`user_of`]): `learner-<teacher>`, `actor-<teacher>` (all
//! actors of a teacher share one) or `router`. That name is the common name of its
//! certificate (`<certificates>/<user>.crt`), its line in `users_file`, and the subject of the
//! access rules.
//!
//! Only listening processes (peer-mode learners, the router) enforce rules. zenoh
//! authenticates the dialler of a link to the acceptor (user/password, client certificate), so
//! only the acceptor knows who is on the other side; the dialler trusts what it dialled because
//! TLS checked the server's certificate against the CA and the dialled address. The rules, per
//! teacher `T` the listener guards, with everything else denied:
//! - `learner-T` may do anything on `geonav/<run>/*/T/*`;
//! - `actor-T` may put only on `exp/T/*`, `stats/T/*` and `ctl/T/*`, never on a key of the
//!   learner (`*/T/learner`: weights, credits, its liveliness token); may subscribe and declare
//!   liveliness tokens under `*/T/*`; and receives only what is under `*/T/*`.

use std::path::Path;

use geonav_common::config::{SecureLink, ZenohSecurity};
use geonav_common::wire::message::Role;
use serde_json::{Value, json};

use crate::TransportError;

/// The zenoh user of a process of `teacher` in `role`.
pub fn user_of(role: Role, teacher: &str) -> String {
    match role {
        Role::Actor => format!("actor-{teacher}"),
        Role::Learner => format!("learner-{teacher}"),
        Role::Distiller => "distiller".into(),
        Role::Supervisor => "supervisor".into(),
    }
}

/// The user of the embedded router.
pub const ROUTER_USER: &str = "router";

/// Every user of a run with these teachers: the router, then each teacher's learner and actors.
pub fn users_of_run(teachers: &[String]) -> Vec<String> {
    let mut users = vec![ROUTER_USER.to_string()];
    for t in teachers {
        users.push(user_of(Role::Learner, t));
        users.push(user_of(Role::Actor, t));
    }
    users
}

/// Who opens a zenoh session: its user, its run, the teachers whose keys it guards when it
/// listens, and whether it listens.
pub struct SessionOwner<'a> {
    pub user: &'a str,
    pub run: &'a str,
    pub guards: &'a [String],
    pub listens: bool,
}

/// What one user's zenoh session needs, checked: its TLS files and its login.
struct UserCredentials {
    /// The CA, the user's certificate and its key (with `tls`).
    tls: Option<[String; 3]>,
    /// The users file and this user's password in it (with a `users_file`).
    login: Option<(String, String)>,
}

/// Finds and checks the files `user` needs (the CA, its certificate and key as PEM, its line
/// in the users file); the error names the key and the file.
fn credentials_of(security: &ZenohSecurity, user: &str) -> Result<UserCredentials, TransportError> {
    let tls = if security.tls {
        let dir = Path::new(&security.certificates);
        Some([
            pem("root_ca", Path::new(&security.root_ca), "CERTIFICATE-----")?,
            pem("certificates", &dir.join(format!("{user}.crt")), "CERTIFICATE-----")?,
            pem("certificates", &dir.join(format!("{user}.key")), "PRIVATE KEY-----")?,
        ])
    } else {
        None
    };
    let login = if security.users_file.is_empty() {
        None
    } else {
        let file = existing("users_file", Path::new(&security.users_file))?;
        let password = password_of(Path::new(&file), user)?;
        Some((file, password))
    };
    Ok(UserCredentials { tls, login })
}

/// Checks that the files `user` needs exist and hold what they should. `geonav up` checks
/// every process of its host before it starts any.
pub fn check_credentials(security: &ZenohSecurity, user: &str) -> Result<(), TransportError> {
    credentials_of(security, user).map(|_| ())
}

/// Adds the TLS, authentication and access-control settings of `security` to `config`.
pub fn secure(config: &mut zenoh::Config, security: &ZenohSecurity, owner: &SessionOwner<'_>) -> Result<(), TransportError> {
    let credentials = credentials_of(security, owner.user)?;
    let mut set = |key: &str, value: Value| {
        let text = value.to_string();
        config.insert_json5(key, &text).map_err(|e| TransportError::setup(format!("zenoh config {key}"), e))
    };
    if let Some([root_ca, cert, key]) = credentials.tls {
        if security.link == SecureLink::Tls {
            tracing::warn!(
                "transport.zenoh.security.link = \"tls\": zenoh 1.10's TLS-over-TCP link is unsound under concurrent reading and \
                 writing (zenoh issue 2557) and can crash this process; \"quic\" is the safe choice where UDP passes"
            );
        }
        // zenoh's QUIC link reads the same TLS settings.
        set("transport/link/tls/root_ca_certificate", json!(root_ca))?;
        set("transport/link/tls/listen_certificate", json!(cert))?;
        set("transport/link/tls/listen_private_key", json!(key))?;
        set("transport/link/tls/connect_certificate", json!(cert))?;
        set("transport/link/tls/connect_private_key", json!(key))?;
        set("transport/link/tls/enable_mtls", json!(security.mtls))?;
        set("transport/link/tls/verify_name_on_connect", json!(true))?;
    }
    if let Some((file, password)) = credentials.login {
        set("transport/auth/usrpwd/user", json!(owner.user))?;
        set("transport/auth/usrpwd/password", json!(password))?;
        set("transport/auth/usrpwd/dictionary_file", json!(file))?;
    }
    if security.access_control && owner.listens {
        set("access_control", access_rules(owner.run, owner.guards, !security.users_file.is_empty(), security.mtls))?;
    }
    Ok(())
}

/// `path` as a string, or an error naming the key and the missing file.
fn existing(key: &str, path: &Path) -> Result<String, TransportError> {
    if !path.is_file() {
        return Err(TransportError::Credentials(format!(
            "transport.zenoh.security.{key}: {} does not exist or is not a file (`geonav credentials` makes a test set)",
            path.display()
        )));
    }
    Ok(path.display().to_string())
}

/// `path`, which must hold a PEM block whose label ends in `label`.
fn pem(key: &str, path: &Path, label: &str) -> Result<String, TransportError> {
    let p = existing(key, path)?;
    let text = std::fs::read_to_string(path)
        .map_err(|e| TransportError::Credentials(format!("transport.zenoh.security.{key}: {}: {e}", path.display())))?;
    let ok = text.lines().any(|l| l.starts_with("-----BEGIN ") && l.ends_with(label));
    if !ok {
        return Err(TransportError::Credentials(format!(
            "transport.zenoh.security.{key}: {} is not a PEM file with a -----BEGIN ...{label} block",
            path.display()
        )));
    }
    Ok(p)
}

/// The password of `user` in a `user:password` file.
pub fn password_of(file: &Path, user: &str) -> Result<String, TransportError> {
    let text = std::fs::read_to_string(file)
        .map_err(|e| TransportError::Credentials(format!("transport.zenoh.security.users_file {}: {e}", file.display())))?;
    for (n, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() {
            continue;
        }
        let Some((u, p)) = line.split_once(':') else {
            return Err(TransportError::Credentials(format!(
                "transport.zenoh.security.users_file {} line {}: expected user:password",
                file.display(),
                n + 1
            )));
        };
        if u.trim() == user {
            let p = p.trim();
            if p.is_empty() {
                return Err(TransportError::Credentials(format!(
                    "transport.zenoh.security.users_file {} line {}: empty password for {user}",
                    file.display(),
                    n + 1
                )));
            }
            return Ok(p.to_string());
        }
    }
    Err(TransportError::Credentials(format!("transport.zenoh.security.users_file {} has no line for user {user:?}", file.display())))
}

/// Every zenoh message kind an access rule can name.
const ALL_MESSAGES: [&str; 9] = [
    "put",
    "delete",
    "declare_subscriber",
    "query",
    "declare_queryable",
    "reply",
    "liveliness_token",
    "declare_liveliness_subscriber",
    "liveliness_query",
];

/// zenoh's `access_control` for a listener guarding `teachers` of `run`: subjects named by
/// user (`by_user`) and/or certificate common name (`by_cert`), default deny.
pub fn access_rules(run: &str, teachers: &[String], by_user: bool, by_cert: bool) -> Value {
    let (mut rules, mut subjects, mut policies) = (Vec::new(), Vec::new(), Vec::new());
    let subject = |user: &str| {
        let mut s = json!({ "id": user });
        if by_user {
            s["usernames"] = json!([user]);
        }
        if by_cert {
            s["cert_common_names"] = json!([user]);
        }
        s
    };
    for t in teachers {
        let key = |channel: &str, id: &str| format!("geonav/{run}/{channel}/{t}/{id}");
        let (learner, actor) = (user_of(Role::Learner, t), user_of(Role::Actor, t));
        rules.push(json!({ "id": format!("{learner}-all"), "permission": "allow", "flows": ["ingress", "egress"], "messages": ALL_MESSAGES, "key_exprs": [key("*", "*")] }));
        rules.push(json!({ "id": format!("{actor}-publishes"), "permission": "allow", "flows": ["ingress"], "messages": ["put"], "key_exprs": [key("exp", "*"), key("stats", "*"), key("ctl", "*")] }));
        rules.push(json!({
            "id": format!("{actor}-declares"), "permission": "allow", "flows": ["ingress"],
            "messages": ["declare_subscriber", "liveliness_token", "declare_liveliness_subscriber", "liveliness_query", "reply"],
            "key_exprs": [key("*", "*")]
        }));
        rules.push(json!({ "id": format!("{actor}-is-not-the-learner"), "permission": "deny", "flows": ["ingress"], "messages": ["put", "delete", "liveliness_token"], "key_exprs": [key("*", "learner")] }));
        rules.push(json!({ "id": format!("{actor}-receives"), "permission": "allow", "flows": ["egress"], "messages": ALL_MESSAGES, "key_exprs": [key("*", "*")] }));
        subjects.push(subject(&learner));
        subjects.push(subject(&actor));
        policies.push(json!({ "id": learner, "subjects": [learner], "rules": [format!("{learner}-all")] }));
        policies.push(json!({
            "id": actor, "subjects": [actor],
            "rules": [format!("{actor}-publishes"), format!("{actor}-declares"), format!("{actor}-is-not-the-learner"), format!("{actor}-receives")]
        }));
    }
    json!({ "enabled": true, "default_permission": "deny", "rules": rules, "subjects": subjects, "policies": policies })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rules_name_every_teacher_and_deny_the_learners_keys_to_actors() {
        let v = access_rules("r1", &["A".into(), "B-sparse".into()], true, false);
        assert_eq!(v["default_permission"], "deny");
        let subjects: Vec<&str> = v["subjects"].as_array().unwrap().iter().map(|s| s["id"].as_str().unwrap()).collect();
        assert_eq!(subjects, ["learner-A", "actor-A", "learner-B-sparse", "actor-B-sparse"]);
        assert!(v["subjects"][0].get("cert_common_names").is_none());
        let deny = v["rules"].as_array().unwrap().iter().find(|r| r["id"] == "actor-A-is-not-the-learner").unwrap();
        assert_eq!(deny["key_exprs"][0], "geonav/r1/*/A/learner");
        // zenoh parses what we generate.
        let mut c = zenoh::Config::default();
        c.insert_json5("access_control", &v.to_string()).unwrap();
    }

    #[test]
    fn a_users_file_is_read_by_user_with_named_errors() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path();
        let f = dir.join("users.txt");
        std::fs::write(&f, "router:abc\nactor-A: s3cret \nbroken\n").unwrap();
        assert_eq!(password_of(&f, "actor-A").unwrap(), "s3cret");
        let err = password_of(&f, "learner-A").unwrap_err().to_string();
        assert!(err.contains("line 3"), "{err}");
        std::fs::write(&f, "router:abc\n").unwrap();
        let err = password_of(&f, "learner-A").unwrap_err().to_string();
        assert!(err.contains("no line for user \"learner-A\""), "{err}");
        let err = password_of(&dir.join("missing"), "x").unwrap_err().to_string();
        assert!(err.contains("missing"), "{err}");
    }
}

//! A test credential set for local use (`geonav credentials`): a CA, a certificate and key per
//! zenoh user signed by it, and a `user:password` file with random passwords. Production
//! deployments bring their own PKI and secrets; the layout is the same (docs/security.md).
//!
//! `<dir>/ca.crt`, `<dir>/ca.key`, `<dir>/<user>.crt`, `<dir>/<user>.key`, `<dir>/users.txt`;
//! keys and the password file are written `0600`. Certificates are ECDSA P-384, carry the user
//! as their common name and every given address (IP or DNS name) as a subject alternative
//! name, and serve as both TLS server and client certificates.

use std::io::Write;
use std::os::unix::fs::OpenOptionsExt;
use std::path::{Path, PathBuf};

use rand::RngExt;
use rcgen::{BasicConstraints, CertificateParams, DnType, ExtendedKeyUsagePurpose, IsCa, Issuer, KeyPair, KeyUsagePurpose};

use geonav_common::config::{SecureLink, ZenohSecurity};

use crate::TransportError;

/// What [`make_test_credentials`] wrote.
#[derive(Debug, Clone)]
pub struct CredentialSet {
    pub dir: PathBuf,
    pub root_ca: PathBuf,
    pub users_file: PathBuf,
    pub users: Vec<String>,
}

/// The CA certificate's file name in a set.
const ROOT_CA_FILE: &str = "ca.crt";
/// The password file's name in a set.
const USERS_FILE: &str = "users.txt";

/// Everything of `[transport.zenoh.security]` on, with the test set in `dir` (its layout:
/// `ca.crt`, `<user>.crt`/`.key`, `users.txt`).
pub fn security_for(dir: &Path) -> ZenohSecurity {
    ZenohSecurity {
        tls: true,
        link: SecureLink::Quic,
        mtls: true,
        root_ca: dir.join(ROOT_CA_FILE).display().to_string(),
        certificates: dir.display().to_string(),
        users_file: dir.join(USERS_FILE).display().to_string(),
        access_control: true,
    }
}

impl CredentialSet {
    /// The security settings that use this set (everything on).
    pub fn security(&self) -> ZenohSecurity {
        security_for(&self.dir)
    }

    /// The same as a `[transport.zenoh.security]` table.
    pub fn security_toml(&self) -> String {
        let s = self.security();
        format!(
            "[transport.zenoh.security]\ntls = {}\nlink = \"{}\"\nmtls = {}\nroot_ca = {:?}\ncertificates = {:?}\nusers_file = {:?}\naccess_control = {}\n",
            s.tls,
            s.link.name(),
            s.mtls,
            s.root_ca,
            s.certificates,
            s.users_file,
            s.access_control
        )
    }
}

fn tls_error(what: &str, e: rcgen::Error) -> TransportError {
    TransportError::Credentials(format!("making the test credentials: {what}: {e}"))
}

/// Writes `contents` to `path`, readable by its owner only when `private`.
fn write(path: &Path, contents: &str, private: bool) -> Result<(), TransportError> {
    let mode = if private { 0o600 } else { 0o644 };
    let io = |e: std::io::Error| TransportError::Credentials(format!("writing {}: {e}", path.display()));
    let mut f = std::fs::OpenOptions::new().write(true).create(true).truncate(true).mode(mode).open(path).map_err(io)?;
    f.write_all(contents.as_bytes()).map_err(io)?;
    f.sync_all().map_err(io)
}

/// Makes a CA and, for each of `users`, a certificate valid for `addresses` (plus `localhost`
/// and `127.0.0.1`), and a password file, in `dir` (created if missing; existing files of the
/// same names are replaced).
pub fn make_test_credentials(dir: &Path, users: &[String], addresses: &[String]) -> Result<CredentialSet, TransportError> {
    std::fs::create_dir_all(dir).map_err(|e| TransportError::Credentials(format!("creating {}: {e}", dir.display())))?;
    let dir = dir.canonicalize().map_err(|e| TransportError::Credentials(format!("{}: {e}", dir.display())))?;
    for u in users {
        if u.is_empty() || !u.chars().all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_') {
            return Err(TransportError::Credentials(format!("user {u:?} must be ASCII letters, digits, '-' or '_'")));
        }
    }

    let ca_key = KeyPair::generate().map_err(|e| tls_error("CA key", e))?;
    let mut ca = CertificateParams::new(Vec::<String>::new()).map_err(|e| tls_error("CA parameters", e))?;
    ca.is_ca = IsCa::Ca(BasicConstraints::Unconstrained);
    ca.distinguished_name.push(DnType::CommonName, "geonav test CA");
    ca.key_usages = vec![KeyUsagePurpose::KeyCertSign, KeyUsagePurpose::CrlSign, KeyUsagePurpose::DigitalSignature];
    let ca_cert = ca.self_signed(&ca_key).map_err(|e| tls_error("CA certificate", e))?;
    let root_ca = dir.join(ROOT_CA_FILE);
    write(&root_ca, &ca_cert.pem(), false)?;
    write(&dir.join("ca.key"), &ca_key.serialize_pem(), true)?;
    let issuer = Issuer::new(ca, &ca_key);

    let mut names: Vec<String> = vec!["localhost".into(), "127.0.0.1".into()];
    for a in addresses {
        if !names.contains(a) {
            names.push(a.clone());
        }
    }
    let mut passwords = String::new();
    let mut rng = rand::rng();
    for user in users {
        let key = KeyPair::generate().map_err(|e| tls_error("key", e))?;
        let mut params =
            CertificateParams::new(names.clone()).map_err(|e| tls_error(&format!("parameters of {user} (addresses {names:?})"), e))?;
        params.distinguished_name.push(DnType::CommonName, user.as_str());
        params.key_usages = vec![KeyUsagePurpose::DigitalSignature];
        params.extended_key_usages = vec![ExtendedKeyUsagePurpose::ServerAuth, ExtendedKeyUsagePurpose::ClientAuth];
        let cert = params.signed_by(&key, &issuer).map_err(|e| tls_error(&format!("certificate of {user}"), e))?;
        write(&dir.join(format!("{user}.crt")), &cert.pem(), false)?;
        write(&dir.join(format!("{user}.key")), &key.serialize_pem(), true)?;
        let password: String = (0..32).map(|_| char::from(b"0123456789abcdef"[rng.random_range(0..16)])).collect();
        passwords.push_str(&format!("{user}:{password}\n"));
    }
    let users_file = dir.join(USERS_FILE);
    write(&users_file, &passwords, true)?;
    Ok(CredentialSet { dir, root_ca, users_file, users: users.to_vec() })
}

//! TLS to the PostgreSQL job database, with libpq's `sslmode` and
//! `sslrootcert` read from `--database-url`, on rustls (ring).
//!
//! | `sslmode` | TLS | the server's certificate |
//! |---|---|---|
//! | `disable` | never | — |
//! | `prefer` (the default, as libpq's) | when the server offers it | not checked |
//! | `require` | always | not checked; with `sslrootcert`, as `verify-ca` (libpq's rule) |
//! | `verify-ca` | always | signed by a CA of `sslrootcert` |
//! | `verify-full` | always | that, and issued for the host named in the URL |
//!
//! `sslrootcert` is a PEM file of CA certificates, or `system`: the
//! Mozilla root set compiled in (`webpki-roots`; so a container image needs
//! no CA bundle), which, as in libpq, asks for `verify-full`. Client
//! certificates (`sslcert`, `sslkey`) and revocation lists are not
//! supported and are refused, as is anything else not understood, rather
//! than ignored. Channel binding is not offered (SCRAM still
//! authenticates; `channel_binding=require` cannot be met).
//!
//! The two `ssl…` parameters are read from the URL form
//! (`postgres://…?sslmode=verify-full&sslrootcert=/ca.pem`), the only
//! form `--database-url` takes; the key-value form (`host=…
//! sslmode=require`, for callers of the library) takes `disable`,
//! `prefer` and `require` only.

use std::{
    future::Future,
    io,
    path::PathBuf,
    pin::Pin,
    sync::Arc,
    task::{Context, Poll},
};

use postgres::tls::{ChannelBinding, MakeTlsConnect, TlsConnect, TlsStream};
use rustls::{
    ClientConfig, DigitallySignedStruct, RootCertStore, SignatureScheme,
    client::{
        WebPkiServerVerifier,
        danger::{HandshakeSignatureValid, ServerCertVerified, ServerCertVerifier},
    },
    crypto::CryptoProvider,
    pki_types::{CertificateDer, ServerName, UnixTime, pem::PemObject},
};
use tokio::io::{AsyncRead, AsyncWrite, ReadBuf};

/// libpq's `sslmode`, as far as it is supported here.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    Disable,
    Prefer,
    Require,
    VerifyCa,
    VerifyFull,
}

impl Mode {
    fn name(self) -> &'static str {
        match self {
            Mode::Disable => "disable",
            Mode::Prefer => "prefer",
            Mode::Require => "require",
            Mode::VerifyCa => "verify-ca",
            Mode::VerifyFull => "verify-full",
        }
    }

    /// The mode the `postgres` crate read from its configuration.
    fn read_by_client(c: &postgres::Config) -> Mode {
        match c.get_ssl_mode() {
            postgres::config::SslMode::Disable => Mode::Disable,
            postgres::config::SslMode::Require => Mode::Require,
            _ => Mode::Prefer,
        }
    }

    /// The `sslmode` the `postgres` crate is given: it knows only whether
    /// TLS is off, optional or required; the checks are ours.
    fn for_client(self) -> &'static str {
        match self {
            Mode::Disable => "disable",
            Mode::Prefer => "prefer",
            _ => "require",
        }
    }
}

/// Where the CA certificates come from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Roots {
    None,
    File(PathBuf),
    /// The Mozilla set compiled in (`webpki-roots`).
    System,
}

/// The TLS settings of a `--database-url`, and the URL left for the
/// `postgres` crate.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Settings {
    pub mode: Mode,
    pub roots: Roots,
    /// The URL with `sslrootcert` taken out and `sslmode` one the
    /// `postgres` crate knows.
    pub url: String,
}

/// Parameters refused, with why.
const REFUSED: &[(&str, &str)] = &[
    ("sslcert", "client certificates are not supported"),
    ("sslkey", "client certificates are not supported"),
    ("sslpassword", "client certificates are not supported"),
    ("sslcrl", "certificate revocation lists are not supported"),
    (
        "sslcrldir",
        "certificate revocation lists are not supported",
    ),
];

/// Read `sslmode` and `sslrootcert` out of `url`. Errors name the
/// parameter and never repeat the rest of the URL (it may hold a
/// password).
pub fn settings(url: &str) -> Result<Settings, String> {
    let is_url = url.starts_with("postgres://") || url.starts_with("postgresql://");
    if !is_url {
        // The key-value form: the `postgres` crate reads its own sslmode
        // (disable, prefer, require; anything else is its error, which
        // the caller reports; only then are these words looked for, so a
        // password holding them is no trouble).
        let mode = match url.parse::<postgres::Config>() {
            Ok(c) => Mode::read_by_client(&c),
            Err(_)
                if ["sslrootcert", "verify-ca", "verify-full"]
                    .iter()
                    .any(|k| url.contains(k)) =>
            {
                return Err("sslrootcert and sslmode=verify-ca/verify-full are read from the URL form only: \
                     postgres://user@host/db?sslmode=verify-full&sslrootcert=/path/ca.pem"
                    .into());
            }
            Err(_) => Mode::Prefer,
        };
        return Ok(Settings {
            mode,
            roots: Roots::None,
            url: url.to_string(),
        });
    }
    // The query starts at the first `?` after the credentials, which end
    // at the first `@` (as the `postgres` crate reads a URL): a password
    // may hold a raw `?`, and splitting there would leave the real
    // sslmode in a parameter the crate reads differently (found by
    // review: `require` read as `prefer`).
    let after_credentials = url.find('@').map_or(0, |i| i + 1);
    let (base, query) = match url[after_credentials..].find('?') {
        Some(i) => (
            &url[..after_credentials + i],
            &url[after_credentials + i + 1..],
        ),
        None => (url, ""),
    };
    let mut mode = None;
    let mut roots = Roots::None;
    let mut kept = Vec::new();
    for pair in query.split('&').filter(|p| !p.is_empty()) {
        let (k, v) = pair.split_once('=').unwrap_or((pair, ""));
        let key = decode(k);
        match key.as_str() {
            "sslmode" => {
                let v = decode(v);
                mode = Some(match v.as_str() {
                    "disable" => Mode::Disable,
                    "prefer" => Mode::Prefer,
                    "require" => Mode::Require,
                    "verify-ca" => Mode::VerifyCa,
                    "verify-full" => Mode::VerifyFull,
                    "allow" => {
                        return Err(
                            "sslmode=allow (plain first, TLS if refused) is not supported: \
                             give disable, prefer, require, verify-ca or verify-full"
                                .into(),
                        );
                    }
                    _ => {
                        return Err(format!(
                            "sslmode `{v}` is not one of disable, prefer, require, verify-ca, verify-full"
                        ));
                    }
                });
            }
            "sslrootcert" => {
                let v = decode(v);
                roots = match v.as_str() {
                    "" => {
                        return Err(
                            "sslrootcert is empty: give a PEM file's path, or `system`".into()
                        );
                    }
                    "system" => Roots::System,
                    path => Roots::File(PathBuf::from(path)),
                };
            }
            k => {
                if let Some((_, why)) = REFUSED.iter().find(|(name, _)| *name == k) {
                    return Err(format!("{k}: {why}"));
                }
                kept.push(pair);
            }
        }
    }
    let mode = match (mode, &roots) {
        (None, Roots::System) | (Some(Mode::VerifyFull), Roots::System) => Mode::VerifyFull,
        (Some(m), Roots::System) => {
            return Err(format!(
                "sslrootcert=system asks for sslmode=verify-full (as libpq), not {}",
                m.name()
            ));
        }
        (None | Some(Mode::Require), Roots::File(_)) => Mode::VerifyCa,
        (Some(m @ (Mode::Disable | Mode::Prefer)), Roots::File(_)) => {
            return Err(format!(
                "sslrootcert is given but sslmode={} would not check the certificate: give verify-ca or verify-full",
                m.name()
            ));
        }
        (Some(m @ (Mode::VerifyCa | Mode::VerifyFull)), Roots::None) => {
            return Err(format!(
                "sslmode={} needs sslrootcert: a PEM file of the CA certificates, or `system` (the Mozilla roots \
                 compiled in)",
                m.name()
            ));
        }
        (Some(m), _) => m,
        (None, Roots::None) => Mode::Prefer,
    };
    let for_client = format!("sslmode={}", mode.for_client());
    kept.push(&for_client);
    let url = format!("{base}?{}", kept.join("&"));
    // The crate must read the sslmode given it: a URL it splits otherwise
    // than here must not connect with less TLS than asked. (One it cannot
    // parse at all is its error, reported by the caller.)
    if let Ok(c) = url.parse::<postgres::Config>()
        && Mode::read_by_client(&c).for_client() != mode.for_client()
    {
        return Err(format!(
            "its sslmode could not be read unambiguously (percent-encode `?`, `@` and `&` in the user name \
             and password); asked {}",
            mode.name()
        ));
    }
    Ok(Settings { mode, roots, url })
}

/// Percent-decoding of a URL query part (`+` left as is, as libpq does).
fn decode(s: &str) -> String {
    percent_encoding::percent_decode_str(s)
        .decode_utf8_lossy()
        .into_owned()
}

/// The connector handed to the `postgres` crate: rustls, configured for
/// the [`Mode`] (for `disable`, never used).
#[derive(Clone)]
pub struct PgTls {
    config: Arc<ClientConfig>,
}

impl std::fmt::Debug for PgTls {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("PgTls")
    }
}

impl PgTls {
    /// Build the connector, reading `sslrootcert` (errors name it).
    pub fn new(s: &Settings) -> Result<PgTls, String> {
        // ring (rustls deprecates its provider for want of post-quantum
        // key exchange; aws-lc-rs, which has it, needs cmake to build):
        // for a job queue on a private network, classical key exchange.
        #[allow(deprecated)]
        let provider = Arc::new(rustls::crypto::ring::default_provider());
        let chain = match s.mode {
            Mode::Disable | Mode::Prefer | Mode::Require => None,
            Mode::VerifyCa | Mode::VerifyFull => Some(
                WebPkiServerVerifier::builder_with_provider(
                    Arc::new(root_store(&s.roots)?),
                    provider.clone(),
                )
                .build()
                .map_err(|e| format!("sslrootcert: {e}"))?,
            ),
        };
        let verifier: Arc<dyn ServerCertVerifier> = match chain {
            Some(webpki) if s.mode == Mode::VerifyFull => webpki,
            chain => Arc::new(Relaxed {
                chain,
                provider: provider.clone(),
            }),
        };
        let mut config = ClientConfig::builder_with_provider(provider)
            .with_safe_default_protocol_versions()
            .map_err(|e| format!("TLS set-up: {e}"))?
            .dangerous()
            .with_custom_certificate_verifier(verifier)
            .with_no_client_auth();
        // PostgreSQL's ALPN name, as libpq 17 sends it: a server of 17 or
        // later requires it for `sslnegotiation=direct`, older ones
        // ignore it.
        config.alpn_protocols = vec![b"postgresql".to_vec()];
        Ok(PgTls {
            config: Arc::new(config),
        })
    }
}

fn root_store(roots: &Roots) -> Result<RootCertStore, String> {
    let mut store = RootCertStore::empty();
    match roots {
        Roots::None => {}
        Roots::System => store.extend(webpki_roots::TLS_SERVER_ROOTS.iter().cloned()),
        Roots::File(path) => {
            let shown = path.display();
            let certs = CertificateDer::pem_file_iter(path)
                .map_err(|e| format!("sslrootcert `{shown}`: {e}"))?;
            for cert in certs {
                let cert = cert.map_err(|e| format!("sslrootcert `{shown}`: {e}"))?;
                store.add(cert).map_err(|e| {
                    format!("sslrootcert `{shown}`: a certificate is not usable: {e}")
                })?;
            }
            if store.is_empty() {
                return Err(format!("sslrootcert `{shown}` holds no PEM certificate"));
            }
        }
    }
    Ok(store)
}

/// The two modes that check less than webpki: `prefer` and `require`
/// (`chain` none: encrypted, the certificate not checked, as libpq) and
/// `verify-ca` (the chain, dates and signatures checked by webpki, the
/// name not: rustls checks the name last). The handshake's signatures
/// are checked either way.
#[derive(Debug)]
struct Relaxed {
    chain: Option<Arc<WebPkiServerVerifier>>,
    provider: Arc<CryptoProvider>,
}

impl ServerCertVerifier for Relaxed {
    fn verify_server_cert(
        &self,
        end_entity: &CertificateDer<'_>,
        intermediates: &[CertificateDer<'_>],
        server_name: &ServerName<'_>,
        ocsp: &[u8],
        now: UnixTime,
    ) -> Result<ServerCertVerified, rustls::Error> {
        let Some(chain) = &self.chain else {
            return Ok(ServerCertVerified::assertion());
        };
        match chain.verify_server_cert(end_entity, intermediates, server_name, ocsp, now) {
            Err(rustls::Error::InvalidCertificate(
                rustls::CertificateError::NotValidForName
                | rustls::CertificateError::NotValidForNameContext { .. },
            )) => Ok(ServerCertVerified::assertion()),
            other => other,
        }
    }

    fn verify_tls12_signature(
        &self,
        message: &[u8],
        cert: &CertificateDer<'_>,
        dss: &DigitallySignedStruct,
    ) -> Result<HandshakeSignatureValid, rustls::Error> {
        rustls::crypto::verify_tls12_signature(
            message,
            cert,
            dss,
            &self.provider.signature_verification_algorithms,
        )
    }

    fn verify_tls13_signature(
        &self,
        message: &[u8],
        cert: &CertificateDer<'_>,
        dss: &DigitallySignedStruct,
    ) -> Result<HandshakeSignatureValid, rustls::Error> {
        rustls::crypto::verify_tls13_signature(
            message,
            cert,
            dss,
            &self.provider.signature_verification_algorithms,
        )
    }

    fn supported_verify_schemes(&self) -> Vec<SignatureScheme> {
        self.provider
            .signature_verification_algorithms
            .supported_schemes()
    }
}

impl<S> MakeTlsConnect<S> for PgTls
where
    S: AsyncRead + AsyncWrite + Unpin + Send + 'static,
{
    type Stream = Stream<S>;
    type TlsConnect = Connect;
    type Error = io::Error;

    /// A host that is no server name (a Unix socket's directory: the
    /// server refuses TLS there) gets a connector that fails if asked.
    fn make_tls_connect(&mut self, domain: &str) -> Result<Connect, io::Error> {
        Ok(Connect {
            config: self.config.clone(),
            name: ServerName::try_from(domain.to_string()).ok(),
        })
    }
}

/// One connection's TLS handshake.
pub struct Connect {
    config: Arc<ClientConfig>,
    name: Option<ServerName<'static>>,
}

impl<S> TlsConnect<S> for Connect
where
    S: AsyncRead + AsyncWrite + Unpin + Send + 'static,
{
    type Stream = Stream<S>;
    type Error = io::Error;
    type Future = Pin<Box<dyn Future<Output = io::Result<Stream<S>>> + Send>>;

    fn connect(self, stream: S) -> Self::Future {
        Box::pin(async move {
            // A TLS refusal (`is_tls_refusal`): waiting does not mend it.
            let name = self.name.ok_or_else(|| {
                io::Error::new(
                    io::ErrorKind::InvalidInput,
                    rustls::Error::General("the host is not a server name TLS can check".into()),
                )
            })?;
            tokio_rustls::TlsConnector::from(self.config)
                .connect(name, stream)
                .await
                .map(Stream)
        })
    }
}

/// A TLS connection to the database.
pub struct Stream<S>(tokio_rustls::client::TlsStream<S>);

impl<S: AsyncRead + AsyncWrite + Unpin> AsyncRead for Stream<S> {
    fn poll_read(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &mut ReadBuf<'_>,
    ) -> Poll<io::Result<()>> {
        Pin::new(&mut self.0).poll_read(cx, buf)
    }
}

impl<S: AsyncRead + AsyncWrite + Unpin> AsyncWrite for Stream<S> {
    fn poll_write(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &[u8],
    ) -> Poll<io::Result<usize>> {
        Pin::new(&mut self.0).poll_write(cx, buf)
    }

    fn poll_flush(mut self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<io::Result<()>> {
        Pin::new(&mut self.0).poll_flush(cx)
    }

    fn poll_shutdown(mut self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<io::Result<()>> {
        Pin::new(&mut self.0).poll_shutdown(cx)
    }
}

impl<S: AsyncRead + AsyncWrite + Unpin> TlsStream for Stream<S> {
    fn channel_binding(&self) -> ChannelBinding {
        ChannelBinding::none()
    }
}

/// Whether `e` (a cause of a failed connection) is TLS refusing the
/// server (a certificate not trusted, not for this host, a handshake
/// failure): waiting does not mend it.
pub fn is_tls_refusal(e: &(dyn std::error::Error + 'static)) -> bool {
    e.downcast_ref::<io::Error>()
        .and_then(|io| io.get_ref())
        .is_some_and(|inner| inner.is::<rustls::Error>())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn s(url: &str) -> Settings {
        settings(url).unwrap()
    }

    #[test]
    fn modes_and_defaults_follow_libpq() {
        let base = "postgres://u:secret@db:5432/jobs";
        let d = s(base);
        assert_eq!((d.mode, &d.roots), (Mode::Prefer, &Roots::None));
        assert_eq!(d.url, format!("{base}?sslmode=prefer"));
        assert_eq!(s(&format!("{base}?sslmode=disable")).mode, Mode::Disable);
        assert_eq!(s(&format!("{base}?sslmode=require")).mode, Mode::Require);
        let full = s(&format!(
            "{base}?application_name=x&sslmode=verify-full&sslrootcert=%2Fetc%2Fca.pem"
        ));
        assert_eq!(full.mode, Mode::VerifyFull);
        assert_eq!(full.roots, Roots::File("/etc/ca.pem".into()));
        assert_eq!(
            full.url,
            format!("{base}?application_name=x&sslmode=require")
        );
        // libpq: require with a root certificate checks it as verify-ca;
        // a root certificate alone says as much.
        for q in ["sslmode=require&sslrootcert=/ca.pem", "sslrootcert=/ca.pem"] {
            assert_eq!(s(&format!("{base}?{q}")).mode, Mode::VerifyCa, "{q}");
        }
        let system = s(&format!("{base}?sslrootcert=system"));
        assert_eq!(
            (system.mode, system.roots),
            (Mode::VerifyFull, Roots::System)
        );
        // The key-value form keeps the postgres crate's three modes; the
        // words of the others in a password are no trouble.
        assert_eq!(s("host=db user=u sslmode=require").mode, Mode::Require);
        assert_eq!(s("host=db user=u").mode, Mode::Prefer);
        assert_eq!(
            s("host=db password=verify-full sslmode=require").mode,
            Mode::Require
        );
    }

    /// A raw `?` in the password is the crate's password, not the query
    /// (found by review: the split at the first `?` read `require` as
    /// `prefer` and put part of the password in an error).
    #[test]
    fn the_query_starts_after_the_credentials_as_the_postgres_crate_reads_it() {
        let url = "postgres://u:p?w@db/jobs?sslmode=require";
        let r = s(url);
        assert_eq!((r.mode, r.url.as_str()), (Mode::Require, url));
        let c: postgres::Config = r.url.parse().unwrap();
        assert_eq!(c.get_password(), Some(&b"p?w"[..]));
        assert_eq!(c.get_dbname(), Some("jobs"));
        assert_eq!(c.get_ssl_mode(), postgres::config::SslMode::Require);
        let e = settings("postgres://u:p?sslmode=zz@db/jobs?sslmode=zzz").unwrap_err();
        assert!(e.contains("`zzz`") && !e.contains("db/jobs"), "{e}");
        assert_eq!(
            s("postgres://u:p?w@db/jobs").url,
            "postgres://u:p?w@db/jobs?sslmode=prefer"
        );
    }

    #[test]
    fn what_cannot_be_honoured_is_refused_by_name_without_the_password() {
        let base = "postgres://u:secret@db/jobs";
        for (q, says) in [
            ("sslmode=verify-fulll", "sslmode `verify-fulll`"),
            ("sslmode=allow", "sslmode=allow"),
            ("sslmode=verify-full", "needs sslrootcert"),
            ("sslmode=verify-ca", "needs sslrootcert"),
            (
                "sslrootcert=system&sslmode=require",
                "asks for sslmode=verify-full",
            ),
            ("sslrootcert=/ca.pem&sslmode=prefer", "would not check"),
            ("sslrootcert=", "sslrootcert is empty"),
            ("sslcert=/c.pem", "client certificates"),
            ("sslkey=/k.pem", "client certificates"),
            ("sslcrl=/r.pem", "revocation"),
        ] {
            let e = settings(&format!("{base}?{q}")).unwrap_err();
            assert!(e.contains(says), "{q}: {e}");
            assert!(!e.contains("secret"), "{q}: {e}");
        }
        let e = settings("host=db password=secret sslmode=verify-full sslrootcert=/ca.pem")
            .unwrap_err();
        assert!(e.contains("URL form only") && !e.contains("secret"), "{e}");
    }

    #[test]
    fn root_files_are_read_and_bad_ones_named() {
        let missing = Settings {
            mode: Mode::VerifyFull,
            roots: Roots::File("/nonexistent/ca.pem".into()),
            url: String::new(),
        };
        let e = PgTls::new(&missing).unwrap_err();
        assert!(e.contains("sslrootcert `/nonexistent/ca.pem`"), "{e}");
        let dir = std::env::temp_dir().join(format!("headneck-tls-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let empty = dir.join("empty.pem");
        std::fs::write(&empty, "no certificate here\n").unwrap();
        let e = PgTls::new(&Settings {
            roots: Roots::File(empty.clone()),
            ..missing.clone()
        })
        .unwrap_err();
        assert!(e.contains("holds no PEM certificate"), "{e}");
        let _ = std::fs::remove_dir_all(&dir);
        // The compiled-in roots and the unchecked modes build.
        for (mode, roots) in [
            (Mode::VerifyFull, Roots::System),
            (Mode::Prefer, Roots::None),
            (Mode::Require, Roots::None),
        ] {
            PgTls::new(&Settings {
                mode,
                roots,
                url: String::new(),
            })
            .unwrap();
        }
    }
}

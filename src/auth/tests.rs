//! Token configuration, verification and the resolution of the access-control mode.

use super::*;
use std::net::SocketAddr;

/// sha256("abc"), FIPS 180-2 appendix B.1.
const ABC: &str = "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad";

fn addr(s: &str) -> SocketAddr {
    s.parse().unwrap()
}

fn set(inline: &str) -> TokenSet {
    TokenSet::parse_inline(inline).unwrap()
}

fn args(listen: &str) -> AuthSettings {
    AuthSettings {
        mode: AuthMode::Auto,
        listen: addr(listen),
        tokens_file: None,
        tokens: None,
        rate_limit_per_minute: 600,
        rate_limit_burst: 100,
    }
}

#[test]
fn a_token_hashes_to_its_sha256_hex() {
    assert_eq!(hash_token("abc"), ABC);
    assert_eq!(tokens::parse_digest(ABC).map(|d| d[0]), Some(0xba));
    assert_eq!(
        tokens::parse_digest(&ABC.to_uppercase()),
        tokens::parse_digest(ABC)
    );
    assert!(tokens::parse_digest(&ABC[1..]).is_none());
    assert!(tokens::parse_digest(&format!("{}g", &ABC[1..])).is_none());
}

#[test]
fn a_presented_token_matches_only_its_own_entry() {
    let tokens = set(&format!(
        "ci:submit:{ABC}, ops:admin:{}",
        hash_token("other")
    ));
    let found = tokens.verify("abc").unwrap();
    assert_eq!((found.name.as_str(), found.role), ("ci", Role::Submit));
    assert_eq!(tokens.verify("other").unwrap().role, Role::Admin);
    assert!(tokens.verify("abd").is_none());
    assert!(tokens.verify("").is_none());
    assert!(tokens.verify(ABC).is_none(), "the digest is not a token");
}

#[test]
fn inline_entries_name_the_item_and_the_broken_rule() {
    let err = TokenSet::parse_inline(&format!("ci:writer:{ABC},bad name:read:{ABC},x:y"))
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("MMPLAN_TOKENS[0].role: must be one of submit, read, admin"),
        "{err}"
    );
    assert!(err.contains("MMPLAN_TOKENS[1].name: must be"), "{err}");
    assert!(
        err.contains("MMPLAN_TOKENS[2]: must be name:role:sha256hex"),
        "{err}"
    );
    let err = TokenSet::parse_inline("ci:read:abc")
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("MMPLAN_TOKENS[0].sha256: must be 64 hexadecimal digits"),
        "{err}"
    );
}

#[test]
fn names_and_tokens_must_be_unique() {
    let twice = set(&format!("a:read:{ABC}")).merged(set(&format!("a:admin:{}", hash_token("x"))));
    assert!(
        twice
            .unwrap_err()
            .to_string()
            .contains("names must be unique")
    );
    let same = set(&format!("a:read:{ABC}")).merged(set(&format!("b:admin:{ABC}")));
    assert!(
        same.unwrap_err()
            .to_string()
            .contains("each token must be different")
    );
}

#[test]
fn json_and_toml_token_files_are_read() {
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("tokens.json");
    std::fs::write(
        &json,
        format!(r#"[{{"name": "ci", "sha256": "{ABC}", "role": "submit"}}]"#),
    )
    .unwrap();
    let toml = dir.path().join("tokens.toml");
    std::fs::write(
        &toml,
        format!("[[tokens]]\nname = \"ci\"\nsha256 = \"{ABC}\"\nrole = \"submit\"\n"),
    )
    .unwrap();
    let wrapped = dir.path().join("wrapped.json");
    std::fs::write(
        &wrapped,
        format!(r#"{{"tokens": [{{"name": "ci", "sha256": "{ABC}", "role": "submit"}}]}}"#),
    )
    .unwrap();
    let a = TokenSet::from_file(&json).unwrap();
    assert_eq!(a.entries().len(), 1);
    assert_eq!(TokenSet::from_file(&toml).unwrap(), a);
    assert_eq!(TokenSet::from_file(&wrapped).unwrap(), a);
}

#[test]
fn a_tokens_file_with_plaintext_or_unknown_fields_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let plain = dir.path().join("plain.json");
    std::fs::write(
        &plain,
        r#"[{"name": "ci", "token": "abc", "role": "submit"}]"#,
    )
    .unwrap();
    let err = TokenSet::from_file(&plain).unwrap_err().to_string();
    assert!(
        err.contains("tokens[0]: plaintext tokens are not accepted"),
        "{err}"
    );
    assert!(err.contains("tokens[0].sha256"), "{err}");
    let unknown = dir.path().join("unknown.json");
    std::fs::write(&unknown, r#"[{"name": "ci", "colour": "red"}]"#).unwrap();
    let err = TokenSet::from_file(&unknown).unwrap_err().to_string();
    assert!(err.contains("tokens[0]: unknown field `colour`"), "{err}");
    let scalar = dir.path().join("scalar.json");
    std::fs::write(&scalar, "42").unwrap();
    let err = TokenSet::from_file(&scalar).unwrap_err().to_string();
    assert!(
        err.contains("expected a list of {name, sha256, role}"),
        "{err}"
    );
    let broken = dir.path().join("broken.toml");
    std::fs::write(&broken, "[[tokens]\nname = ").unwrap();
    let err = TokenSet::from_file(&broken).unwrap_err().to_string();
    assert!(err.contains("is not valid TOML"), "{err}");
    let missing = dir.path().join("missing.json");
    let err = TokenSet::from_file(&missing).unwrap_err().to_string();
    assert!(err.contains("reading the tokens file"), "{err}");
}

#[test]
fn auto_mode_is_off_on_loopback_and_on_elsewhere() {
    let none = TokenSet::default();
    let some = set(&format!("ci:read:{ABC}"));
    for listen in [
        "127.0.0.1:8080",
        "127.3.4.5:80",
        "[::1]:8080",
        "[::ffff:127.0.0.1]:80",
    ] {
        assert!(
            !resolve_auth(AuthMode::Auto, addr(listen), &none).unwrap(),
            "{listen}"
        );
        assert!(
            resolve_auth(AuthMode::Auto, addr(listen), &some).unwrap(),
            "{listen}"
        );
    }
    for listen in ["0.0.0.0:8080", "[::]:8080", "192.0.2.7:8080"] {
        assert!(
            resolve_auth(AuthMode::Auto, addr(listen), &some).unwrap(),
            "{listen}"
        );
        let err = resolve_auth(AuthMode::Auto, addr(listen), &none).unwrap_err();
        assert!(matches!(
            err,
            AuthConfigError::NonLoopbackWithoutTokens { .. }
        ));
    }
}

#[test]
fn required_needs_tokens_and_off_is_off_everywhere() {
    let none = TokenSet::default();
    let some = set(&format!("ci:read:{ABC}"));
    assert!(resolve_auth(AuthMode::Required, addr("127.0.0.1:1"), &some).unwrap());
    assert!(matches!(
        resolve_auth(AuthMode::Required, addr("127.0.0.1:1"), &none),
        Err(AuthConfigError::RequiredWithoutTokens)
    ));
    assert!(!resolve_auth(AuthMode::Off, addr("0.0.0.0:1"), &none).unwrap());
    assert!(!resolve_auth(AuthMode::Off, addr("0.0.0.0:1"), &some).unwrap());
}

#[test]
fn serving_on_all_interfaces_without_tokens_is_refused_in_one_line() {
    let err = AuthConfig::from_settings(&args("0.0.0.0:8080"))
        .unwrap_err()
        .to_string();
    assert!(
        err.starts_with("refusing to listen on the non-loopback address 0.0.0.0:8080"),
        "{err}"
    );
    assert!(!err.contains('\n'));
    let mut a = args("0.0.0.0:8080");
    a.tokens = Some(format!("ci:admin:{ABC}"));
    let config = AuthConfig::from_settings(&a).unwrap();
    assert!(config.required);
    let mut a = args("0.0.0.0:8080");
    a.mode = AuthMode::Off;
    assert!(!AuthConfig::from_settings(&a).unwrap().required);
}

#[test]
fn loopback_without_tokens_needs_no_token() {
    let config = AuthConfig::from_settings(&args("127.0.0.1:8080")).unwrap();
    assert!(!config.required);
    assert_eq!(
        config.rate_limit,
        RateLimit {
            per_minute: 600,
            burst: 100
        }
    );
}

#[test]
fn the_configuration_holds_only_digests() {
    let mut a = args("127.0.0.1:0");
    a.tokens = Some(format!("ci:submit:{}", hash_token("s3cret-token-value")));
    let config = AuthConfig::from_settings(&a).unwrap();
    let shown = format!("{config:?} {a:?}");
    assert!(!shown.contains("s3cret-token-value"));
    assert_eq!(config.tokens.entries()[0].sha256.len(), 32);
    assert!(config.tokens.verify("s3cret-token-value").is_some());
}

#[test]
fn callers_see_their_own_jobs_unless_they_read_everything() {
    let submit = Caller::Token {
        name: "a".into(),
        role: Role::Submit,
    };
    assert!(submit.may_see(Some("a")));
    assert!(!submit.may_see(Some("b")));
    assert!(!submit.may_see(None));
    assert_eq!(submit.owner_filter(), Some("a"));
    for role in [Role::Read, Role::Admin] {
        let c = Caller::Token {
            name: "r".into(),
            role,
        };
        assert!(c.may_see(Some("a")) && c.may_see(None));
        assert_eq!(c.owner_filter(), None);
    }
    assert!(Caller::Anonymous.may_see(Some("a")));
    assert_eq!(Caller::Anonymous.owner(), None);
}

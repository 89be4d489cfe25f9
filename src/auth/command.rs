//! `mmplan token hash`: read a token on stdin and print the SHA-256 hex that the service's
//! token configuration holds, so plaintext tokens never go into configuration files or
//! environment variables. With `--name` and `--role` it prints the whole inline entry for
//! `MMPLAN_TOKENS` (`name:role:sha256hex`).

use super::{Role, hash_token};
use clap::{Args, Subcommand, ValueEnum};
use std::io::{Read, Write};

#[derive(Debug, Args)]
pub struct TokenArgs {
    #[command(subcommand)]
    pub command: TokenCommand,
}

#[derive(Debug, Subcommand)]
pub enum TokenCommand {
    /// Read a token on stdin (surrounding whitespace ignored), print its SHA-256 hex.
    Hash {
        /// Print `name:role:sha256hex` for MMPLAN_TOKENS (needs --role too).
        #[arg(long, requires = "role")]
        name: Option<String>,
        /// The role of the printed entry (needs --name too).
        #[arg(long, value_enum, requires = "name")]
        role: Option<RoleArg>,
    },
}

/// A role on the command line.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum RoleArg {
    Submit,
    Read,
    Admin,
}

impl From<RoleArg> for Role {
    fn from(r: RoleArg) -> Self {
        match r {
            RoleArg::Submit => Role::Submit,
            RoleArg::Read => Role::Read,
            RoleArg::Admin => Role::Admin,
        }
    }
}

/// The token read from `input`: trimmed, non-empty, visible ASCII only.
fn read_token(input: impl Read) -> Result<String, String> {
    let mut text = String::new();
    input
        .take(64 * 1024)
        .read_to_string(&mut text)
        .map_err(|e| format!("reading the token from stdin: {e}"))?;
    let token = text.trim();
    if token.is_empty() {
        return Err(
            "no token on stdin (pipe it in: `printf %s \"$TOKEN\" | mmplan token hash`)".into(),
        );
    }
    if !token.bytes().all(|b| b.is_ascii_graphic()) {
        return Err(
            "a token must be visible ASCII without spaces (it is sent in an HTTP header)".into(),
        );
    }
    Ok(token.to_owned())
}

/// Run `mmplan token …` on `input` and `output`.
pub fn run(args: &TokenArgs, input: impl Read, mut output: impl Write) -> Result<(), String> {
    match &args.command {
        TokenCommand::Hash { name, role } => {
            let token = read_token(input)?;
            let digest = hash_token(&token);
            let line = match (name, role) {
                (Some(name), Some(role)) => {
                    format!("{name}:{}:{digest}", Role::from(*role).as_str())
                }
                _ => digest,
            };
            writeln!(output, "{line}").map_err(|e| e.to_string())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hash(input: &str, name: Option<&str>, role: Option<RoleArg>) -> Result<String, String> {
        let args = TokenArgs {
            command: TokenCommand::Hash {
                name: name.map(str::to_owned),
                role,
            },
        };
        let mut out = Vec::new();
        run(&args, input.as_bytes(), &mut out)?;
        Ok(String::from_utf8(out).unwrap())
    }

    #[test]
    fn the_hash_is_the_sha256_hex_of_the_trimmed_token() {
        // sha256("abc"), FIPS 180-2 appendix B.1.
        let abc = "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad\n";
        assert_eq!(hash("abc", None, None).unwrap(), abc);
        assert_eq!(hash("  abc\r\n", None, None).unwrap(), abc);
    }

    #[test]
    fn with_a_name_and_role_it_prints_the_inline_entry() {
        let line = hash("abc\n", Some("ci"), Some(RoleArg::Submit)).unwrap();
        assert_eq!(
            line,
            "ci:submit:ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad\n"
        );
    }

    #[test]
    fn empty_input_and_tokens_with_spaces_are_refused() {
        assert!(hash("\n", None, None).unwrap_err().contains("no token"));
        assert!(
            hash("a b", None, None)
                .unwrap_err()
                .contains("visible ASCII")
        );
    }
}

//! `wrmr user`: the accounts of a data folder (add, list, passwd, remove), with or without a
//! server running on it. Passwords are read from standard input only (`--password-stdin`),
//! never from the command line, where other users of the machine could see them.

use std::io::BufRead;
use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Args, Subcommand};
use server::accounts::Accounts;

#[derive(Subcommand)]
pub(crate) enum UserCommand {
    /// Add a user; the first one ever added owns the models made before any account.
    Add {
        name: String,
        /// The user administers users and reads the whole activity log.
        #[arg(long)]
        admin: bool,
        #[command(flatten)]
        password: PasswordStdin,
        #[command(flatten)]
        data: Data,
    },
    /// List every user, removed ones included.
    List {
        #[command(flatten)]
        data: Data,
    },
    /// Set a user's password; the user's browser sessions end.
    Passwd {
        name: String,
        #[command(flatten)]
        password: PasswordStdin,
        #[command(flatten)]
        data: Data,
    },
    /// Remove a user: it can no longer sign in; its sessions and tokens end.
    Remove {
        name: String,
        #[command(flatten)]
        data: Data,
    },
}

#[derive(Args)]
pub(crate) struct PasswordStdin {
    /// Read the password from the first line of standard input.
    #[arg(long = "password-stdin", required = true)]
    password_stdin: bool,
}

#[derive(Args)]
pub(crate) struct Data {
    /// The data folder (default: the user's data folder, `.../wrmr`), as for `wrmr serve`.
    #[arg(long)]
    data: Option<PathBuf>,
}

impl Data {
    fn open(&self) -> Result<Accounts, String> {
        let dir = self
            .data
            .clone()
            .or_else(server::default_data_dir)
            .ok_or("this system has no user data folder; pass --data DIR")?;
        Accounts::open(&dir).map_err(|e| e.to_string())
    }
}

/// The first line of standard input, without its line ending.
fn read_password() -> Result<String, String> {
    let mut line = String::new();
    std::io::stdin()
        .lock()
        .read_line(&mut line)
        .map_err(|e| format!("cannot read the password from standard input: {e}"))?;
    let password = line.strip_suffix('\n').map(|l| l.strip_suffix('\r').unwrap_or(l)).unwrap_or(&line);
    if password.is_empty() {
        return Err("no password on standard input (give it as the first line)".to_string());
    }
    Ok(password.to_string())
}

pub(crate) fn run(command: &UserCommand) -> Result<ExitCode, String> {
    match command {
        UserCommand::Add { name, admin, data, .. } => {
            let accounts = data.open()?;
            let claimed = accounts.add(name, &read_password()?, *admin).map_err(|e| e.to_string())?;
            let role = if *admin { "admin" } else { "user" };
            println!("added {role} {name}");
            if claimed > 0 {
                println!("{name} now owns the {claimed} model(s) made before any account");
            }
        }
        UserCommand::List { data } => {
            for account in data.open()?.list().map_err(|e| e.to_string())? {
                let role = if account.admin { "admin" } else { "user" };
                let removed = account.removed.map(|at| format!("  removed {at}")).unwrap_or_default();
                println!("{}\t{role}\tadded {}{removed}", account.name, account.created);
            }
        }
        UserCommand::Passwd { name, data, .. } => {
            let accounts = data.open()?;
            accounts.set_password(name, &read_password()?).map_err(|e| e.to_string())?;
            println!("changed the password of {name}; its browser sessions have ended");
        }
        UserCommand::Remove { name, data } => {
            data.open()?.remove(name).map_err(|e| e.to_string())?;
            println!("removed {name}; its sessions and tokens have ended");
        }
    }
    Ok(ExitCode::SUCCESS)
}

//! The `urplan` command.

fn main() -> std::process::ExitCode {
    // Die quietly on a closed pipe (`urplan model --json | head`), as Unix
    // tools do, instead of panicking inside println!.
    #[cfg(unix)]
    // SAFETY: restoring the default disposition of one signal at start-up,
    // before any thread exists.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    urplan_host_sim::cli::main()
}

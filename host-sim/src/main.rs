//! The `urplan` command.

fn main() -> std::process::ExitCode {
    urplan_host_sim::cli::main()
}

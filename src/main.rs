//! The `reachgrasp` binary: the command line ([`cli`]) over the library.

mod cli;

fn main() {
    // Like any Unix filter: a closed pipe (`reachgrasp learn mug | head`) ends the process
    // quietly instead of panicking inside `println!`.
    #[cfg(unix)]
    // SAFETY: restoring the default disposition of SIGPIPE before any thread starts.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    std::process::exit(cli::main_exit_code(std::env::args().collect()));
}

//! `cfg(headneck_pg)` when `HEADNECK_TEST_DATABASE_URL` is set at build
//! time: the PostgreSQL tests (`tests/postgres.rs`) then run; without it
//! they are reported as ignored, with the reason.
fn main() {
    println!("cargo::rustc-check-cfg=cfg(headneck_pg)");
    println!("cargo::rerun-if-changed=build.rs");
    println!("cargo::rerun-if-env-changed=HEADNECK_TEST_DATABASE_URL");
    if std::env::var_os("HEADNECK_TEST_DATABASE_URL").is_some_and(|v| !v.is_empty()) {
        println!("cargo::rustc-cfg=headneck_pg");
    }
}

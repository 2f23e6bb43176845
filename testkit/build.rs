//! Builds the C half of the logger (src/logger.c): a C-variadic function, which stable Rust
//! cannot define, that formats the message with the C library's vsnprintf.
fn main() {
    println!("cargo:rerun-if-changed=src/logger.c");
    cc::Build::new()
        .file("src/logger.c")
        .warnings(true)
        .extra_warnings(true)
        .compile("astsmc_testkit_logger");
}

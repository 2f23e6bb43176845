//! Named test cases that each collect what went wrong, so that a test runs every case and
//! reports all failures at once with how many cases ran (the conformance matrices).

/// One case: the problems found (none: passed).
#[derive(Default)]
pub struct Case {
    pub errs: Vec<String>,
}

impl Case {
    pub fn expect(&mut self, ok: bool, what: impl FnOnce() -> String) {
        if !ok {
            self.errs.push(what());
        }
    }
    pub fn status(&mut self, got: u32, want: u32, what: &str) {
        self.expect(got == want, || {
            format!("{what}: status {got}, expected {want}")
        });
    }
    pub fn result(&mut self, r: Result<(), String>) {
        if let Err(e) = r {
            self.errs.push(e);
        }
    }
}

/// A group of cases, counted and reported together by [`Cases::finish`].
pub struct Cases {
    group: &'static str,
    run: usize,
    failed: Vec<String>,
}

impl Cases {
    pub fn new(group: &'static str) -> Self {
        Self {
            group,
            run: 0,
            failed: Vec::new(),
        }
    }
    pub fn case(&mut self, name: impl Into<String>, f: impl FnOnce(&mut Case)) {
        self.run += 1;
        let mut c = Case::default();
        f(&mut c);
        if !c.errs.is_empty() {
            self.failed
                .push(format!("{}: {}", name.into(), c.errs.join("; ")));
        }
    }
    pub fn finish(self) {
        println!(
            "conformance/{}: {} cases run, {} passed, {} failed",
            self.group,
            self.run,
            self.run - self.failed.len(),
            self.failed.len()
        );
        assert!(self.run > 0, "no case ran");
        assert!(
            self.failed.is_empty(),
            "{} of {} cases failed:\n{}",
            self.failed.len(),
            self.run,
            self.failed.join("\n")
        );
    }
}

//! The report: one row per check, with a plain-text table.

use core::fmt;
use std::time::Duration;

/// What a check is expected to do.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Expect {
    /// The check must pass.
    Pass,
    /// The check demonstrates an erratum of the paper (or of the variant under test): it must
    /// fail, and its `max_error` says by how much.
    Fail,
}

/// The group a check belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Section {
    /// Central differences of the law's lower-order functions along the flow (issue item 1).
    FiniteDifferences,
    /// Forward-mode autodiff (num-dual) through the law's primal functions (item 2a).
    Autodiff,
    /// Identities of the closed loop along a simulated trajectory (item 3).
    ClosedLoop,
    /// Algebraic properties and the errata.
    Properties,
}

impl Section {
    /// Heading for the table.
    pub fn title(self) -> &'static str {
        match self {
            Section::FiniteDifferences => "finite differences along the flow",
            Section::Autodiff => "autodiff (num-dual) through the primal functions",
            Section::ClosedLoop => "closed loop (paper scenario, Dormand-Prince 5(4))",
            Section::Properties => "properties and errata",
        }
    }
}

/// One check.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    /// Its group.
    pub section: Section,
    /// What is checked (with the paper's equation numbers).
    pub check: String,
    /// The largest error measured (its definition is in `note` and in [`crate::TOLERANCES`]).
    pub max_error: f64,
    /// The tolerance it is compared with.
    pub tolerance: f64,
    /// `max_error <= tolerance` (false for a NaN error).
    pub pass: bool,
    /// Whether it must pass or demonstrates an erratum.
    pub expect: Expect,
    /// How it was measured, where the worst case was, why a failure is expected.
    pub note: String,
}

impl Row {
    pub(crate) fn new(
        section: Section,
        check: impl Into<String>,
        max_error: f64,
        tolerance: f64,
        expect: Expect,
        note: impl Into<String>,
    ) -> Self {
        Self {
            section,
            check: check.into(),
            max_error,
            tolerance,
            pass: max_error <= tolerance,
            expect,
            note: note.into(),
        }
    }

    /// The row did what it was expected to do (passed, or failed as an erratum predicts).
    pub fn as_expected(&self) -> bool {
        self.pass == (self.expect == Expect::Pass)
    }

    /// `pass`, `FAIL`, `fails, expected` (an erratum shown) or `UNEXPECTED PASS`.
    pub fn verdict(&self) -> &'static str {
        match (self.pass, self.expect) {
            (true, Expect::Pass) => "pass",
            (false, Expect::Pass) => "FAIL",
            (false, Expect::Fail) => "fails, expected",
            (true, Expect::Fail) => "UNEXPECTED PASS",
        }
    }
}

/// The result of [`crate::run`]: every check, and what was run.
#[derive(Clone, Debug, PartialEq)]
pub struct Report {
    /// The law checked.
    pub law: String,
    /// Its variant.
    pub variant: crate::Variant,
    /// Domain points checked (after rejection).
    pub domain_points: usize,
    /// Points taken along the closed-loop trajectory, checked as well.
    pub trajectory_points: usize,
    /// The seed of the domain sample.
    pub seed: u64,
    /// Wall time of the whole run.
    pub elapsed: Duration,
    /// The checks.
    pub rows: Vec<Row>,
}

impl Report {
    /// Every row did what it was expected to do.
    pub fn ok(&self) -> bool {
        self.rows.iter().all(Row::as_expected)
    }

    /// The rows that did not do what they were expected to do.
    pub fn unexpected(&self) -> impl Iterator<Item = &Row> {
        self.rows.iter().filter(|r| !r.as_expected())
    }

    /// The row whose check starts with `prefix`, if any.
    pub fn row(&self, prefix: &str) -> Option<&Row> {
        self.rows.iter().find(|r| r.check.starts_with(prefix))
    }
}

fn sci(v: f64) -> String {
    if v == 0.0 {
        "0".into()
    } else {
        format!("{v:.2e}")
    }
}

impl fmt::Display for Report {
    /// One block per section; per check a line `verdict  max_error <= tolerance  check` and the
    /// note indented below it.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "quadtrack verify: {}", self.law)?;
        writeln!(
            f,
            "variant {}: {} domain points (seed {}) + {} points along the closed-loop trajectory, {:.2} s",
            self.variant,
            self.domain_points,
            self.seed,
            self.trajectory_points,
            self.elapsed.as_secs_f64()
        )?;
        let mut section = None;
        for r in &self.rows {
            if section != Some(r.section) {
                section = Some(r.section);
                writeln!(f)?;
                writeln!(f, "{}", r.section.title())?;
                writeln!(
                    f,
                    "  {:<15}  {:>9}    {:<9}  check",
                    "result", "max error", "tolerance"
                )?;
            }
            let cmp = if r.pass { "<=" } else { "> " };
            writeln!(
                f,
                "  {:<15}  {:>9} {cmp} {:<9}  {}",
                r.verdict(),
                sci(r.max_error),
                sci(r.tolerance),
                r.check
            )?;
            if !r.note.is_empty() {
                writeln!(f, "  {:<15}  {:>9}    {:<9}    {}", "", "", "", r.note)?;
            }
        }
        writeln!(f)?;
        let bad: Vec<_> = self.unexpected().collect();
        if bad.is_empty() {
            writeln!(
                f,
                "all {} checks as expected (\"fails, expected\": an erratum of the paper, shown by how much; tolerances: quadtrack_verify::TOLERANCES)",
                self.rows.len()
            )
        } else {
            writeln!(
                f,
                "{} of {} checks NOT as expected:",
                bad.len(),
                self.rows.len()
            )?;
            for r in bad {
                writeln!(f, "  {}: {}", r.verdict(), r.check)?;
            }
            if self.variant == crate::Variant::Paper {
                writeln!(
                    f,
                    "why: the paper variant reads (62)-(63) literally with the kinematics (55), which miss + S(zbar) chi \
                     in zbar' (ERRATA 6), so its alpha_omega' is off by k3 z0 S(zbar) chi and tau does not give \
                     omega_e' = -K4 omega_e (64)"
                )?;
            }
            Ok(())
        }
    }
}

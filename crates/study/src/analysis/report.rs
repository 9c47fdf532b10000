//! `report.md` of a Monte Carlo study: Table II beside the paper's, the
//! tests and the claims, in words.

use super::*;

impl Analysis {
    /// `report.md`.
    pub fn report(&self, meta: &Value) -> String {
        let mut s = String::new();
        let _ = writeln!(s, "# Monte Carlo comparison (Section IV-A2)\n");
        let _ = writeln!(
            s,
            "{} trials, master seed {}, trajectory `{}` ({} s at T = {} s), noise σ = {} rad/s on {}. \
             Each trial draws a point load m_p ~ U(0, 10) kg at d_p ~ U(−0.5, 0.5) m, friction F_r, F_l ~ U(0.001, 0.5), \
             one noise sequence and one ẑ₀ ~ N(0, 0.025 I); the eight controllers run on exactly these, from zero initial tracking error.\n",
            meta["trials"], meta["seed"], meta["trajectory"].as_str().unwrap_or("?"), meta["duration"], meta["period"],
            meta["noise_std"], meta["noise_mode"].as_str().unwrap_or("?")
        );
        let custom: Vec<String> = meta[crate::montecarlo::CUSTOM_KEY]
            .as_array()
            .map(|a| {
                a.iter()
                    .filter_map(|n| n.as_str().map(|n| format!("`{n}`")))
                    .collect()
            })
            .unwrap_or_default();
        if !custom.is_empty() {
            let _ = writeln!(
                s,
                "Controllers registered from outside dualctl, run in every trial on the same robot, noise, reference and ẑ₀ as the eight: {}. \
                 Their rows follow the eight's; like NTNA and PTNA they have no rank and take no part in the tests on the six adaptive controllers.\n",
                custom.join(", ")
            );
        }
        let faults = faults_of(meta);
        if !faults.is_empty() {
            let list: Vec<String> = faults.iter().map(|f| format!("`{f}`")).collect();
            let _ = writeln!(
                s,
                "Faults injected, the same schedule in every trial and for every controller: {}.\n",
                list.join(", ")
            );
        }
        let _ = writeln!(s, "## Table II\n");
        let _ = writeln!(s, "Ours, with the paper's values in brackets. C(k_end) = Σₖ ‖pᵣ(k) − p(k)‖² over the run's control instants, in m² (the heading error, in rad, counts alike); its variance in m⁴. Quantiles are SPSS's HAVERAGE (R type 6); the variance uses n − 1; the rank orders the six adaptive controllers by the mean of ln C.\n");
        let rank = |r: Option<usize>| r.map_or("-".into(), |r| r.to_string());
        md_table(
            &mut s,
            "Controller | Median [m²] | IQR [m²] | Mean [m²] | Variance [m⁴] | Rank | diverged runs",
            self.table_ii_rows().map(|(c, stats, paper_rank)| {
                let mut cells = vec![c.kind.label().to_string()];
                cells.extend(
                    stats.map(|(ours, paper)| format!("{} ({})", fmt_v(ours), paper_value(paper))),
                );
                cells.push(format!(
                    "{} ({})",
                    rank(c.rank),
                    rank(paper_rank.map(|r| r as usize))
                ));
                cells.push(c.n_diverged.to_string());
                cells
            }),
        );
        let div: usize = self.controllers.iter().map(|c| c.n_diverged).sum();
        if div > 0 {
            let _ = writeln!(s, "\nA diverged run (wheel speed beyond the divergence threshold or the robot 10 km away) is stopped and marked; its cost is +∞ (∞ above). Medians, quartiles and the Kruskal–Wallis ranks count it as the worst cost; means, variances, the moments of ln C and the parametric tests use only the runs that did not diverge.");
        }
        let _ = writeln!(s, "\n![boxplot](boxplot.png)\n\n*Fig. 6: boxplot of the cost distributions (log axis; ○ outliers beyond 1.5, ✱ extremes beyond 3 box lengths).*\n");
        let _ = writeln!(s, "## Normality of the log costs\n");
        let _ = writeln!(s, "As in the paper, the skewed costs are log-transformed before the parametric tests. Skewness and excess kurtosis of ln C (the paper found both within ±1):\n");
        let o = |v: Option<f64>| v.map_or("-".into(), |x| format!("{x:.3}"));
        md_table(
            &mut s,
            "Controller | mean ln C | sd ln C | skewness | excess kurtosis",
            self.controllers.iter().map(|c| {
                vec![
                    c.kind.label().to_string(),
                    format!("{:.3}", c.log_mean),
                    format!("{:.3}", c.log_sd),
                    o(c.log_skewness),
                    o(c.log_kurtosis),
                ]
            }),
        );
        let _ = writeln!(s, "\n![normality](normality.png)\n");
        let _ = writeln!(s, "## Tests on the six adaptive controllers (α = 0.05)\n");
        let ft = |name: &str, h0: &str, t: &Option<FTest>| {
            match t {
            Some(t) => format!(
                "- **{name}**. H0: {h0}. F({:.0}, {:.2}) = {:.4}, p = {}: {}.\n",
                t.df1,
                t.df2,
                t.statistic,
                fmt_p(t.p),
                decision(t.p)
            ),
            None => format!(
                "- **{name}**: not computable (a controller has fewer than two runs that did not diverge).\n"
            ),
        }
        };
        s.push_str(&ft(
            "Levene's test (mean-centred, on ln C)",
            "the six populations of ln C have equal variances",
            &self.tests.levene,
        ));
        s.push_str(&ft(
            "Welch's F (on ln C)",
            "the six controllers have the same mean ln C",
            &self.tests.welch,
        ));
        s.push_str(&ft(
            "Brown–Forsythe F* (on ln C)",
            "the six controllers have the same mean ln C",
            &self.tests.brown_forsythe,
        ));
        match &self.tests.kruskal_wallis {
            Some(kw) => {
                let _ = writeln!(s, "- **Kruskal–Wallis H (on C)**. H0: the six cost distributions are identical. H({:.0}) = {:.4}, p = {}: {}.\n", kw.df, kw.statistic, fmt_p(kw.p), decision(kw.p));
            }
            None => {
                let _ = writeln!(s, "- **Kruskal–Wallis H (on C)**: not computable.\n");
            }
        }
        let _ = writeln!(s, "### Games–Howell post hoc (on ln C)\n");
        md_table(
            &mut s,
            "A | B | mean ln C(A) − mean ln C(B) | SE | t | df | p | decision",
            self.games_howell.iter().map(|p| {
                let decision = if p.p < 0.05 {
                    "different"
                } else {
                    "not different"
                };
                vec![
                    self.name(p.a).to_string(),
                    self.name(p.b).to_string(),
                    format!("{:.4}", p.mean_diff),
                    format!("{:.4}", p.se),
                    format!("{:.3}", p.t),
                    format!("{:.1}", p.df),
                    fmt_p(p.p),
                    decision.to_string(),
                ]
            }),
        );
        let mut order: Vec<usize> = (0..6).collect();
        order.sort_by_key(|&i| self.controllers[i].rank);
        let _ = writeln!(
            s,
            "\n**Ranking** by mean ln C (best first): {}.",
            order
                .iter()
                .map(|&i| self.name(i))
                .collect::<Vec<_>>()
                .join(" < ")
        );
        let mut neigh = Vec::new();
        for w in order.windows(2) {
            let p = self
                .games_howell
                .iter()
                .find(|p| (p.a == w[0] && p.b == w[1]) || (p.a == w[1] && p.b == w[0]));
            if let Some(p) = p {
                neigh.push(format!(
                    "{} vs {}: p = {} ({})",
                    self.name(w[0]),
                    self.name(w[1]),
                    fmt_p(p.p),
                    if p.p < 0.05 {
                        "significant"
                    } else {
                        "not significant"
                    }
                ));
            }
        }
        let _ = writeln!(s, "Neighbours in the ranking: {}.\n", neigh.join("; "));
        let _ = writeln!(s, "![means](means.png)\n\n*Fig. 7: mean of ln C with its 95 % confidence interval (x̄ ± t₀.₉₇₅,ₙ₋₁ s/√n).*\n");
        let _ = writeln!(s, "## The paper's claims, checked\n");
        for c in self.claims() {
            let _ = writeln!(
                s,
                "- {} — **{}** ({}).",
                c.claim,
                if c.holds() { "holds" } else { "does not hold" },
                c.detail
            );
        }
        s
    }
}

/// Writes a Markdown table: the header row `| {columns} |` (the column
/// names separated by ` | `), its rule (a `---` a column), then each row of
/// cells.
fn md_table(s: &mut String, columns: &str, rows: impl Iterator<Item = Vec<String>>) {
    let _ = writeln!(s, "| {columns} |");
    let _ = writeln!(s, "|{}", "---|".repeat(columns.split(" | ").count()));
    for cells in rows {
        let _ = writeln!(s, "| {} |", cells.join(" | "));
    }
}

//! Fig. 5: the paths and the errors and torque of the ideal-plant runs.

use super::{path_panel, share_y, signal_panel, MODE_COLOURS, SCHEMES, SIGNALS};
use dualctl_plot::Figure;
use dualctl_sim::{ControllerKind, SimResult};

/// The reference controllers drawn with the three modes in Fig. 5 b-e:
/// computed torque on the nominal model (NTNA) and on the true robot (PTNA).
const REFERENCES: [(ControllerKind, (u8, u8, u8)); 2] = [
    (ControllerKind::Ntna, (0, 0, 0)),
    (ControllerKind::Ptna, (150, 150, 150)),
];

/// Fig. 5: (a) the two dual controllers' paths from the initial error,
/// (b-e) the errors and torque of the three modes of each scheme with NTNA
/// and PTNA, the two columns of a row on the same y scale.
pub fn fig5(
    path_runs: &[(ControllerKind, SimResult)],
    results: &[(ControllerKind, SimResult)],
) -> Figure {
    let get = |k: ControllerKind| {
        results
            .iter()
            .find(|(kk, _)| *kk == k)
            .map_or(&[][..], |r| r.1.records.as_slice())
    };
    let mut fig = Figure::new(
        "Fig. 5: (i) UT-based and (ii) EKF-based schemes, with computed torque on the nominal (NTNA) and true (PTNA) model",
    )
    .with_columns(2)
    .with_panel_size(620, 360);
    for (k, r) in path_runs {
        let label = if *k == ControllerKind::UtDua {
            "(a.i)"
        } else {
            "(a.ii)"
        };
        fig = fig.with_panel(path_panel(
            &format!("{label} {} from a non-zero initial error", k.label()),
            &[(k.label(), &r.records)],
        ));
    }
    let schemes = SCHEMES;
    for (si, s) in SIGNALS.iter().enumerate() {
        let letter = ["b", "c", "d", "e"][si];
        let mut row: Vec<_> = schemes
            .iter()
            .map(|(tag, kinds)| {
                let runs: Vec<_> = REFERENCES
                    .iter()
                    .map(|(k, c)| (k.label(), get(*k), Some(*c)))
                    .chain(
                        kinds
                            .iter()
                            .enumerate()
                            .map(|(i, k)| (k.label(), get(*k), Some(MODE_COLOURS[i]))),
                    )
                    .collect();
                signal_panel(&format!("({letter}.{tag}) {}", s.0), s, &runs)
            })
            .collect();
        share_y(&mut row);
        for p in row {
            fig = fig.with_panel(p);
        }
    }
    fig
}

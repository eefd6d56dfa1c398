//! The extension stages' helpers (`figures::ext_common`) on inputs with known
//! answers, the ensemble part of a claim's tolerance, and what an ensemble
//! stage writes: the seeds in its CSV and the report's "Beyond the paper"
//! section.

use granchain::figures::ext_common::{self as ec, Seeds};
use granchain::figures::{Judge, Mode};
use granchain::ledger::Verdict;
use granchain::pipeline;
use granchain::sim::{ChainMakeup, Direction, MassProfile, RunSpec};

#[test]
fn mean_and_standard_error_of_known_values() {
    // 1, 2, 3, 4: mean 2.5, sample variance 5/3, standard error sqrt(5/12).
    let m = ec::mean_se([1.0, 2.0, f64::NAN, 3.0, 4.0]);
    assert_eq!(m.count, 4, "the NaN is left out");
    assert!((m.mean - 2.5).abs() < 1e-15);
    assert!((m.se - (5.0f64 / 12.0).sqrt()).abs() < 1e-15);
    let one = ec::mean_se([7.0]);
    assert_eq!(one.mean, 7.0);
    assert!(one.se.is_nan(), "one value has no standard error");
    assert_eq!(ec::mean_se([]).count, 0);
}

#[test]
fn seeds_are_listed_and_written_as_a_range() {
    let s = Seeds { first: 5, count: 3 };
    assert_eq!(s.list(), vec![5, 6, 7]);
    assert_eq!(s.text(), "5..=7");
    assert_eq!(Seeds { first: 0, count: 0 }.text(), "none");
}

#[test]
fn time_steps_are_halved_until_the_chain_allows_them() {
    let uniform = RunSpec::new(2.5, 0.0, 10.0);
    assert_eq!(
        ec::time_steps(&uniform, Mode::Quick),
        (Mode::Quick.dt(), Mode::Quick.dt2())
    );
    let mut taper = RunSpec::new(2.5, 0.0, 10.0);
    taper.n_granules = Some(60);
    taper.chain = ChainMakeup {
        masses: MassProfile::RadiusTaper {
            direction: Direction::Forward,
            q: 0.05,
        },
        ..ChainMakeup::default()
    };
    let (dt, dt2) = ec::time_steps(&taper, Mode::Quick);
    let max = taper.max_dt();
    assert!(dt < Mode::Quick.dt(), "the light end needs a smaller step");
    assert!(
        dt2 <= max && 2.0 * dt2 > max,
        "the largest halving that fits: {dt2} vs {max}"
    );
    assert_eq!(dt2, 2.0 * dt);
}

#[test]
fn a_predicted_claim_names_its_source_and_carries_the_ensemble_error() {
    let j = Judge::with_steps("ext99", 0.005, 0.01);
    let c = j
        .claim("ext99.x", "x.")
        .values((1.3, 1.3 + 3e-4))
        .ensemble(4e-4, 64)
        .near(1.0, 0.05, "5 %");
    let c = ec::predicted(c, "theory X");
    assert_eq!(c.verdict, Verdict::Differs);
    assert_eq!(c.tolerance_parts.len(), 2);
    assert!(
        (c.tolerance.unwrap() - 5e-4).abs() < 1e-12,
        "3e-4 and 4e-4 in quadrature"
    );
    assert!(c.tolerance_parts[1].source.contains("64 seeds"));
    assert!(c.definition.ends_with("Prediction: theory X."));
    let f = c.finding.unwrap();
    assert!(
        f.contains("against the prediction") && !f.contains("paper"),
        "{f}"
    );
    assert_eq!(c.dt, Some(0.005));
}

#[test]
fn an_ensemble_stage_lists_its_seeds_and_the_report_opens_beyond_the_paper() {
    let root = super::figures::run_stage("ext02");
    let csv = std::fs::read_to_string(root.join("data/ext02.csv")).unwrap();
    let header = csv.lines().find(|l| !l.starts_with('#')).unwrap();
    assert!(header.ends_with(",seeds"), "{header}");
    let p = granchain::figures::ext02_mass_disorder::PARAMS.of(Mode::Tiny);
    assert!(csv.contains(&p.seeds.text()));
    let page = std::fs::read_to_string(pipeline::write_report(&root).unwrap()).unwrap();
    assert!(page.contains("id=\"beyond\"") && page.contains("Beyond the paper"));
    let beyond = page.find("id=\"beyond\"").unwrap();
    assert!(
        page.find("id=\"ext02\"").unwrap() > beyond,
        "ext02 sits in the section"
    );
    let _ = std::fs::remove_dir_all(&root);
}

#[test]
fn a_standard_error_is_printed_to_two_significant_figures() {
    assert_eq!(ec::sig2(0.000_341), "0.00034");
    assert_eq!(ec::sig2(0.0123), "0.012");
    assert_eq!(ec::sig2(12.3), "12");
    let m = ec::MeanSe {
        mean: 1.0,
        se: 2.5e-4,
        count: 64,
    };
    assert_eq!(ec::pm(&m), "1.000 +- 0.00025", "not \"0.000\"");
}

#[test]
fn the_taper_csv_gives_the_gamma_of_its_friction_runs() {
    let root = super::figures::run_stage("ext01");
    let csv = std::fs::read_to_string(root.join("data/ext01.csv")).unwrap();
    let mut lines = csv.lines().filter(|l| !l.starts_with('#'));
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = header.iter().position(|h| *h == "gamma").unwrap();
    let p = granchain::figures::ext01_taper::PARAMS.of(Mode::Tiny);
    assert!(p.gamma > 0.0);
    for l in lines {
        let g: f64 = l.split(',').nth(col).unwrap().parse().unwrap();
        assert_eq!(g, p.gamma, "{l}");
    }
    let _ = std::fs::remove_dir_all(&root);
}

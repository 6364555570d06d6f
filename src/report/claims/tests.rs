//! Unit tests of [`super`].

use super::*;

/// A joint that passes every claim: the 4 s default run's joint 1, rounded.
fn good() -> JointMetrics {
    let mut m = JointMetrics {
        rms_e_after_rad: Some(1e-4),
        tau_c_share_after: Some(0.01),
        tau_c_eliminated_from_s: Some(0.1),
        rms_s_p_after: Some(0.01),
        max_abs_tau_after_nm: Some(93.0),
        max_abs_tau_ideal_nm: Some(80.0),
        std_dtau_after_nm: Some(0.3),
        std_dtau_ideal_nm: Some(0.08),
        end_window_from_s: Some(3.6),
        rms_e_end_rad: Some(1.7e-3),
        ..JointMetrics::default()
    };
    m.set_weight_norms((1245.0, 31.7), (784.0, 11.7));
    m
}

/// PD alone: ten times the error.
fn baseline(ours: &JointMetrics) -> Baseline {
    let pd = JointMetrics {
        rms_s_p_after: ours.rms_s_p_after.map(|v| 10.0 * v),
        rms_e_end_rad: ours.rms_e_end_rad.map(|v| 10.0 * v),
        ..ours.clone()
    };
    Baseline {
        controller: "pd".into(),
        metrics: vec![pd],
        phases_rms_e_rad: None,
    }
}

fn find(claims: &[Claim], id: ClaimId) -> &Claim {
    claims
        .iter()
        .find(|c| c.id == id)
        .unwrap_or_else(|| panic!("no claim {id:?}: {claims:#?}"))
}

fn judge(m: JointMetrics, base: Option<&Baseline>, evidence: &Evidence) -> Vec<Claim> {
    claims(&[m], None, base, 1.0, evidence, &Status::Completed)
}

#[test]
fn the_torque_claims_read_fail_on_a_chattering_run_and_state_their_factors() {
    // The 30 s default run's joint 1, rounded: kN m spikes, increments 6e4 × the ideal's.
    let chattering = JointMetrics {
        max_abs_tau_after_nm: Some(5108.0),
        std_dtau_after_nm: Some(4806.0),
        std_dtau_ideal_nm: Some(0.079),
        ..good()
    };
    let c = judge(chattering, None, &Evidence::default());
    let bound = find(&c, ClaimId::BoundedTorque);
    assert_eq!(bound.pass, Some(false));
    assert!(bound.claim.contains("≤ 2 × max |τ*|"), "{}", bound.claim);
    assert_eq!(bound.this_run, "63.9 × (5108/80.0 N m)");
    let smooth = find(&c, ClaimId::NoChattering);
    assert_eq!(smooth.pass, Some(false));
    assert!(smooth.claim.contains("≤ 10 × std(Δτ*)"), "{}", smooth.claim);
    // Exactly at the factors the claims still pass; just above, they fail.
    for (scale, pass) in [(1.0, true), (1.001, false)] {
        let edge = JointMetrics {
            max_abs_tau_after_nm: Some(TORQUE_BOUND_FACTOR * 80.0 * scale),
            std_dtau_after_nm: Some(CHATTER_FACTOR * 0.08 * scale),
            ..good()
        };
        let c = judge(edge, None, &Evidence::default());
        assert_eq!(find(&c, ClaimId::BoundedTorque).pass, Some(pass));
        assert_eq!(find(&c, ClaimId::NoChattering).pass, Some(pass));
    }
}

#[test]
fn without_an_analytic_model_the_torque_claims_read_na_with_the_reason() {
    let refused = JointMetrics {
        max_abs_tau_ideal_nm: None,
        std_dtau_ideal_nm: None,
        ..good()
    };
    let evidence = Evidence {
        ideal_torque_missing: Some("joint 'elbow' has stiffness 1 N m/rad".into()),
        weights_missing: None,
    };
    let c = judge(refused, None, &evidence);
    for id in [ClaimId::BoundedTorque, ClaimId::NoChattering] {
        let claim = find(&c, id);
        assert_eq!(claim.pass, None);
        assert!(claim.this_run.contains("stiffness"), "{}", claim.this_run);
    }
    // A constant reference has no scale for the increments: n/a, not a division by 0.
    let still = JointMetrics {
        std_dtau_ideal_nm: Some(0.0),
        ..good()
    };
    let claim = find(
        &judge(still, None, &Evidence::default()),
        ClaimId::NoChattering,
    )
    .clone();
    assert_eq!(claim.pass, None);
    assert!(claim.this_run.contains("constant"), "{}", claim.this_run);
}

#[test]
fn weights_that_grow_fail_and_missing_weights_say_why() {
    let mut growing = good();
    growing.set_weight_norms((100.0, 10.0), (104.0, 10.6));
    let c = judge(growing, None, &Evidence::default());
    let w = find(&c, ClaimId::WeightsSettle);
    assert_eq!(w.pass, Some(false), "‖w2‖ grew 6 %");
    assert_eq!(w.this_run, "W1 +4.0 %, w2 +6.0 %");
    let mut settled = good();
    settled.set_weight_norms((100.0, 10.0), (104.9, 9.0));
    let c = judge(settled, None, &Evidence::default());
    assert_eq!(find(&c, ClaimId::WeightsSettle).pass, Some(true));
    let none = JointMetrics {
        w1_norm_growth_last_quarter: None,
        w2_norm_growth_last_quarter: None,
        ..good()
    };
    let evidence = Evidence {
        ideal_torque_missing: None,
        weights_missing: Some("integrator has no weights".into()),
    };
    let w = find(&judge(none, None, &evidence), ClaimId::WeightsSettle).clone();
    assert_eq!(w.pass, None);
    assert_eq!(w.this_run, "n/a (integrator has no weights)");
}

#[test]
fn the_end_of_run_tracking_is_judged_against_pd_alone() {
    let ours = good();
    let worse = Baseline {
        controller: "pd".into(),
        metrics: vec![JointMetrics {
            rms_e_end_rad: Some(1e-3),
            ..good()
        }],
        phases_rms_e_rad: None,
    };
    let c = judge(ours.clone(), Some(&worse), &Evidence::default());
    let end = find(&c, ClaimId::EndOfRun);
    assert_eq!(end.pass, Some(false), "1.7 mrad against PD's 1.0");
    assert!(end.claim.contains("t ≥ 3.6 s"), "{}", end.claim);
    assert_eq!(end.this_run, "1.700 vs 1.000 mrad");
    let c = judge(ours, None, &Evidence::default());
    let end = find(&c, ClaimId::EndOfRun);
    assert_eq!(end.pass, None);
    assert!(end.this_run.contains("no PD-alone baseline"));
}

#[test]
fn too_little_evidence_reads_na_and_a_bad_run_reads_fail() {
    let short = vec![JointMetrics::default(); 2];
    let verdicts = claims(
        &short,
        None,
        None,
        1.0,
        &Evidence::default(),
        &Status::Completed,
    );
    assert!(verdicts.iter().all(|c| c.pass.is_none()), "{verdicts:#?}");
    let share = find(&verdicts, ClaimId::TauCShare);
    assert_eq!(share.pass, None);
    let bad = JointMetrics {
        rms_e_after_rad: Some(0.05),
        tau_c_share_after: Some(0.5),
        ..JointMetrics::default()
    };
    let verdicts = claims(
        &[bad.clone(), bad.clone(), bad],
        None,
        None,
        1.0,
        &Evidence::default(),
        &Status::Completed,
    );
    assert_eq!(verdicts.len(), 21, "seven claims for each of three joints");
    // The three old claims fail; the four new ones lack their evidence.
    let judged: Vec<&Claim> = verdicts.iter().filter(|c| c.pass.is_some()).collect();
    assert_eq!(judged.len(), 9, "{verdicts:#?}");
    assert!(
        judged.iter().all(|c| c.pass == Some(false)),
        "{verdicts:#?}"
    );
    assert_eq!(verdicts[20].joint, 3);
}

#[test]
fn a_diverged_run_fails_every_claim_even_where_its_numbers_look_good() {
    let good = good();
    let diverged = Status::Diverged {
        step: 1500,
        t_s: 1.5,
        reason: "x".into(),
    };
    let base = baseline(&good);
    let ok = claims(
        std::slice::from_ref(&good),
        None,
        Some(&base),
        1.0,
        &Evidence::default(),
        &Status::Completed,
    );
    assert_eq!(ok.len(), 8);
    assert!(ok.iter().all(|c| c.pass == Some(true)), "{ok:#?}");
    let bad = claims(
        &[good],
        None,
        Some(&base),
        1.0,
        &Evidence::default(),
        &diverged,
    );
    assert!(bad.iter().all(|c| c.pass == Some(false)), "{bad:#?}");
    assert!(bad[0].this_run.starts_with("diverged at t = 1.500 s"));
}

#[test]
fn every_claim_is_recognised_by_its_text_and_read_back_with_its_id() {
    let good = good();
    let th = TheoremCheck {
        bounds: crate::control::fel::TheoremBounds::default(),
        n_hidden: 200,
        alpha: 25.0,
        condition_11_rhs: 1.0,
        condition_11_holds: true,
        abs_s_c0_nm: None,
        hitting_time_bound_12_s: None,
        hitting_time_measured_s: None,
        design: None,
    };
    for end_window in [Some(3.6), None] {
        let m = JointMetrics {
            end_window_from_s: end_window,
            ..good.clone()
        };
        let base = baseline(&m);
        let all = claims(
            &[m],
            Some(std::slice::from_ref(&th)),
            Some(&base),
            1.0,
            &Evidence::default(),
            &Status::Completed,
        );
        let ids: Vec<ClaimId> = all.iter().map(|c| c.id).collect();
        assert_eq!(ids, ClaimId::ALL, "one claim of each id, in table order");
        for c in &all {
            assert_eq!(ClaimId::of_text(&c.claim), Some(c.id), "{}", c.claim);
            let json = serde_json::to_value(c).unwrap();
            assert!(json.get("id").is_none(), "summary.json keeps its keys");
            let back: Claim = serde_json::from_value(json).unwrap();
            assert_eq!(&back, c);
        }
    }
    assert!(ClaimId::of_text("something else").is_none());
}

#[test]
fn the_printed_table_fits_100_columns_cuts_no_figure_and_ends_with_the_verdict() {
    // Six joints, one of which fails its weights, and one whose figures read n/a.
    let mut joints: Vec<JointMetrics> = (0..6).map(|_| good()).collect();
    joints[3].set_weight_norms((1000.0, 10.0), (3000.0, 30.0));
    joints[5].rms_e_after_rad = None;
    let base = Baseline {
        metrics: joints
            .iter()
            .map(|m| baseline(m).metrics.remove(0))
            .collect(),
        ..baseline(&joints[0])
    };
    let all = claims(
        &joints,
        None,
        Some(&base),
        1.0,
        &Evidence::default(),
        &Status::Completed,
    );
    let text = ClaimsTable(&all).to_string();
    for line in text.lines() {
        assert!(
            width(line) <= TABLE_WIDTH,
            "{} columns: {line}",
            width(line)
        );
    }
    for c in &all {
        let figure = compact(&c.this_run);
        assert!(
            text.contains(figure),
            "`{figure}` (joint {}) not printed in full",
            c.joint
        );
    }
    let pass = all.iter().filter(|c| c.pass == Some(true)).count();
    let na = all.iter().filter(|c| c.pass.is_none()).count();
    assert!(
        na > 0 && pass < all.len() - na,
        "the fixture has a FAIL and an n/a"
    );
    let verdict = text.lines().last().unwrap();
    assert!(
        verdict.starts_with(&format!(
            "{pass} of {} claims pass, {na} n/a; FAIL: ",
            all.len()
        )),
        "{verdict}"
    );
    assert!(verdict.contains("weights settle (joint 4)"), "{verdict}");
    // Every joint has its column: six joints in blocks.
    for j in 1..=6 {
        assert!(
            text.contains(&format!("joint {j}")),
            "no column for joint {j}:\n{text}"
        );
    }
}

#[test]
fn the_verdict_of_a_clean_run_names_no_failure() {
    let all = judge(good(), Some(&baseline(&good())), &Evidence::default());
    assert!(all.iter().all(|c| c.pass != Some(false)), "{all:#?}");
    let v = Verdict(&all).to_string();
    assert_eq!(v, format!("{n} of {n} claims pass", n = all.len()));
}

#[test]
fn alpha_is_shown_to_four_significant_digits_and_no_more() {
    assert_eq!(sig4_short(300.0), "300");
    assert_eq!(sig4_short(25.0), "25");
    assert_eq!(sig4_short(1.2952177960303877), "1.295");
    assert_eq!(sig4_short(6046.632132894857), "6047");
    assert_eq!(sig4_short(0.0012345678), "0.001235");
    assert_eq!(sig4_short(0.0), "0");
}

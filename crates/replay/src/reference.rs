//! The reference, for the scorer: [`reference_truth`] turns a
//! [`ReferenceTrack`] into truth samples in the front end's map frame and
//! time. The front end ([`crate::process_drive`]) never calls it; only the
//! options named *oracle* do ([`crate::process_drive_oracle`]).

use vdbench_types::TruthSample;

use crate::drive::{ReferenceTrack, ReplayData};
use crate::frontend::{interpolate_truth, truth_from_track};
use crate::geodesy::LocalTangentPlane;
use crate::options::FrontEndOptions;
use crate::records::{dedup_time, Span, TrackPoint};
use crate::reference_frame::reference_in_map;
use crate::ReplayError;

/// The reference must cover at least this fraction of the replayed span.
const MIN_REFERENCE_COVERAGE: f64 = 0.9;

/// The reference as truth for the scorer: placed in the front end's map
/// frame (`data.origin`; a reference in another frame per
/// [`FrontEndOptions::reference_frame`]), cut to its span, times relative
/// to its t0. The front end itself never reads a reference outside an
/// oracle option.
pub fn reference_truth(
    reference: &ReferenceTrack,
    data: &ReplayData,
    opts: &FrontEndOptions,
) -> Result<Vec<TruthSample>, ReplayError> {
    reference_truth_noted(reference, data, opts).map(|(truth, _)| truth)
}

/// [`reference_truth`] and its note of how the reference was placed in the
/// map frame (none for a reference in the GNSS's own frame).
pub fn reference_truth_noted(
    reference: &ReferenceTrack,
    data: &ReplayData,
    opts: &FrontEndOptions,
) -> Result<(Vec<TruthSample>, Vec<String>), ReplayError> {
    let plane = data.origin.map(LocalTangentPlane::new);
    let span = Span {
        t0: data.t0_s,
        t_end: data.t0_s + data.report.span_s,
    };
    // The GNSS the estimators fused, in absolute time: only a fit of the
    // reference's frame uses it.
    let gnss: Vec<TrackPoint> = data
        .gnss
        .iter()
        .map(|g| TrackPoint {
            t_s: g.t_s + data.t0_s,
            x_m: g.x_m,
            y_m: g.y_m,
            z_m: f64::NAN,
            vel_enu_mps: [f64::NAN; 3],
            psi_rad: f64::NAN,
            sigma_m: f64::NAN,
            quality: None,
        })
        .collect();
    let mut notes = Vec::new();
    let truth = reference_truth_in_span(reference, plane.as_ref(), &gnss, span, opts, &mut notes)?;
    Ok((truth, notes))
}

pub(crate) fn reference_truth_in_span(
    reference: &ReferenceTrack,
    plane: Option<&LocalTangentPlane>,
    gnss: &[TrackPoint],
    span: Span,
    opts: &FrontEndOptions,
    notes: &mut Vec<String>,
) -> Result<Vec<TruthSample>, ReplayError> {
    let (track, note) = reference_in_map(
        &reference.file,
        &reference.track,
        plane,
        gnss,
        &opts.reference_frame,
    )?;
    notes.extend(note);
    let track = dedup_time(track).0;
    // Its coverage note stays the front end's business (the report has a
    // coverage line of its own).
    reference_stream(&reference.file, &track, span, opts, &mut Vec::new())
}

/// Reference → truth (computed on the whole track so the differences at
/// the span's edges use real neighbours), cut to the span, with a sample
/// interpolated at each edge of the span the track brackets (so every
/// estimate inside the reference is scored, the last ones included), then
/// shifted to t0. Refused when it covers < 90 % of the span.
fn reference_stream(
    file: &std::path::Path,
    track: &[TrackPoint],
    span: Span,
    opts: &FrontEndOptions,
    notes: &mut Vec<String>,
) -> Result<Vec<TruthSample>, ReplayError> {
    let full = truth_from_track(track, opts.reference_min_speed_mps);
    let mut cut: Vec<TruthSample> = Vec::with_capacity(full.len() + 2);
    let edge = |t: f64| interpolate_truth(&full, t);
    cut.extend(full.iter().filter(|s| span.contains(s.t_s)).copied());
    if let Some(s) = edge(span.t0).filter(|_| full.first().is_some_and(|f| f.t_s < span.t0)) {
        if cut.first().map_or(true, |f| f.t_s > s.t_s + 1e-9) {
            cut.insert(0, s);
        }
    }
    if let Some(s) = edge(span.t_end).filter(|_| full.last().is_some_and(|l| l.t_s > span.t_end)) {
        if cut.last().map_or(true, |l| l.t_s < s.t_s - 1e-9) {
            cut.push(s);
        }
    }
    for s in &mut cut {
        s.t_s -= span.t0;
    }
    let len = span.t_end - span.t0;
    let (a, b) = (
        cut.first().map_or(f64::NAN, |s| s.t_s),
        cut.last().map_or(f64::NAN, |s| s.t_s),
    );
    let covered = if a.is_finite() && b.is_finite() {
        (b - a) / len
    } else {
        0.0
    };
    if covered.is_nan() || covered < MIN_REFERENCE_COVERAGE {
        return Err(ReplayError::ReferenceCoverage {
            file: file.to_path_buf(),
            reference_start_s: a,
            reference_end_s: b,
            span_start_s: 0.0,
            span_end_s: len,
            percent: 100.0 * covered,
        });
    }
    notes.push(format!(
        "reference: {} samples over {a:.3}–{b:.3} s ({:.1} % of the span); ψ = course at ≥ {} m/s (held below), u,v = velocity in that heading, r and a from central differences",
        cut.len(),
        100.0 * covered,
        opts.reference_min_speed_mps
    ));
    Ok(cut)
}

//! The fixes an INS-style filter buffers between IMU samples (`ins-ekf`,
//! `es-ins`): they are applied in time order at the next IMU iteration.

use crate::GnssFix;

/// Fixes buffered between IMU samples. A fixed capacity keeps the loop
/// allocation-free; if a caller delivers more fixes between two IMU samples
/// than this, the oldest are dropped (only the newest matter to a filter that
/// then updates with each in time order).
pub(crate) const PENDING_CAPACITY: usize = 16;

/// Buffers `fix` (a fix with a non-finite time or position is ignored),
/// dropping the oldest when `pending` is full.
pub(crate) fn buffer_fix(pending: &mut Vec<GnssFix>, fix: &GnssFix) {
    if !(fix.t_s.is_finite() && fix.x_m.is_finite() && fix.y_m.is_finite()) {
        return;
    }
    if pending.len() == PENDING_CAPACITY {
        pending.remove(0);
    }
    pending.push(*fix);
}

/// The fix an INS-style filter starts from at an IMU sample at `t_s`: the
/// latest buffered one at or before it (1 ns of slack for a fix stamped with
/// the sample). It and every earlier one leave `pending`; with none, nothing
/// changes.
pub(crate) fn take_start_fix(pending: &mut Vec<GnssFix>, t_s: f64) -> Option<GnssFix> {
    let fix = pending
        .iter()
        .rev()
        .find(|f| f.t_s <= t_s + 1e-9)
        .copied()?;
    pending.retain(|f| f.t_s > t_s + 1e-9);
    Some(fix)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn full_buffers_drop_the_oldest_and_bad_fixes_are_ignored() {
        let mut p = Vec::with_capacity(PENDING_CAPACITY);
        for k in 0..PENDING_CAPACITY + 2 {
            buffer_fix(&mut p, &GnssFix::position(k as f64, 1.0, 2.0));
        }
        buffer_fix(&mut p, &GnssFix::position(f64::NAN, 1.0, 2.0));
        buffer_fix(&mut p, &GnssFix::position(99.0, f64::INFINITY, 2.0));
        assert_eq!(p.len(), PENDING_CAPACITY);
        assert_eq!(p[0].t_s, 2.0);
        assert_eq!(p[PENDING_CAPACITY - 1].t_s, (PENDING_CAPACITY + 1) as f64);
    }

    #[test]
    fn the_start_fix_is_the_latest_at_or_before_the_sample() {
        let mut p: Vec<GnssFix> = [1.0, 2.0, 3.0]
            .map(|t| GnssFix::position(t, t, 0.0))
            .to_vec();
        assert_eq!(take_start_fix(&mut p, 0.5), None);
        assert_eq!(p.len(), 3);
        // 2 s - 1e-10: within the slack of the fix at 2 s.
        assert_eq!(
            take_start_fix(&mut p, 2.0 - 1e-10).map(|f| f.x_m),
            Some(2.0)
        );
        assert_eq!(p.iter().map(|f| f.t_s).collect::<Vec<_>>(), [3.0]);
    }
}

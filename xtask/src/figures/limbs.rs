//! The limbs of a hand-arm (the arm, finger 1, …): one panel each in Figs. 7 and 9. The CSV
//! does not say which limb a joint is on; the caller does, from the robot model, or the joint
//! names do.

/// A limb's name and its joints, in model order.
pub type Limb<'a> = (String, Vec<&'a str>);

/// `joints` (model order) grouped by `limbs` (name → joint names) when given; else by each
/// name's prefix before its last `_` (`arm_j1` → `arm`, `f1_j3` → `f1`; a name without `_` is
/// its own limb), in order of first appearance.
pub fn group<'a>(
    joints: &[&'a str],
    limbs: &[(String, Vec<String>)],
) -> Result<Vec<Limb<'a>>, String> {
    if limbs.is_empty() {
        let mut out: Vec<Limb<'a>> = Vec::new();
        for &j in joints {
            let prefix = j.rsplit_once('_').map_or(j, |(p, _)| p);
            match out.iter_mut().find(|(name, _)| name == prefix) {
                Some((_, members)) => members.push(j),
                None => out.push((prefix.to_string(), vec![j])),
            }
        }
        return Ok(out);
    }
    let (mut out, mut seen) = (Vec::new(), Vec::new());
    for (name, members) in limbs {
        let mut found = Vec::new();
        for m in members {
            let Some(&j) = joints.iter().find(|j| **j == m) else {
                return Err(format!("limb `{name}`: joint `{m}` is not in the file"));
            };
            if seen.contains(&j) {
                return Err(format!("joint `{j}` is listed twice in the limbs given"));
            }
            seen.push(j);
            found.push(j);
        }
        if !found.is_empty() {
            out.push((name.clone(), found));
        }
    }
    if let Some(j) = joints.iter().find(|j| !seen.contains(j)) {
        return Err(format!("joint `{j}` is in none of the limbs given"));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    const JOINTS: [&str; 7] = ["arm_j1", "arm_j2", "f1_j1", "f1_j2", "f2_j1", "f2_j2", "wrist"];

    fn limb(name: &str, joints: &[&str]) -> (String, Vec<String>) {
        (name.to_string(), joints.iter().map(|j| j.to_string()).collect())
    }

    #[test]
    fn without_limbs_joints_group_by_name_prefix() {
        let limbs = group(&JOINTS, &[]).unwrap();
        let expected: Vec<Limb<'_>> = vec![
            ("arm".into(), vec!["arm_j1", "arm_j2"]),
            ("f1".into(), vec!["f1_j1", "f1_j2"]),
            ("f2".into(), vec!["f2_j1", "f2_j2"]),
            ("wrist".into(), vec!["wrist"]),
        ];
        assert_eq!(limbs, expected);
        // Only the last `_` splits; interleaved joints still gather under their prefix.
        let limbs = group(&["finger_1_j1", "arm_j1", "finger_1_j2"], &[]).unwrap();
        assert_eq!(limbs[0], ("finger_1".to_string(), vec!["finger_1_j1", "finger_1_j2"]));
        assert_eq!(limbs[1], ("arm".to_string(), vec!["arm_j1"]));
    }

    #[test]
    fn given_limbs_win_over_names() {
        let given = [
            limb("arm", &["arm_j1", "arm_j2", "wrist"]),
            limb("finger 1", &["f1_j1", "f1_j2"]),
            limb("finger 2", &["f2_j1", "f2_j2"]),
        ];
        let limbs = group(&JOINTS, &given).unwrap();
        assert_eq!(limbs[0], ("arm".to_string(), vec!["arm_j1", "arm_j2", "wrist"]));
        assert_eq!(limbs[2], ("finger 2".to_string(), vec!["f2_j1", "f2_j2"]));
    }

    #[test]
    fn given_limbs_must_cover_the_joints_once() {
        let partial = [limb("arm", &["arm_j1", "arm_j2"])];
        assert_eq!(
            group(&JOINTS, &partial).unwrap_err(),
            "joint `f1_j1` is in none of the limbs given"
        );
        let unknown = [limb("arm", &["arm_j9"])];
        assert_eq!(
            group(&JOINTS, &unknown).unwrap_err(),
            "limb `arm`: joint `arm_j9` is not in the file"
        );
        let twice = [limb("a", &["arm_j1"]), limb("b", &["arm_j1"])];
        assert_eq!(
            group(&JOINTS, &twice).unwrap_err(),
            "joint `arm_j1` is listed twice in the limbs given"
        );
        let repeated = [limb("a", &["arm_j1", "arm_j1"])];
        assert_eq!(
            group(&JOINTS, &repeated).unwrap_err(),
            "joint `arm_j1` is listed twice in the limbs given"
        );
    }
}

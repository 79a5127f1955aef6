//! Site leases as plain decisions: given what the lease bucket holds and what this instance
//! believes it holds, which sites to acquire, renew, release or give up. No I/O here; the
//! cluster adapter reads the bucket, calls [`plan`] and carries the actions out.
//!
//! Every live instance renews a presence key; a site's preferred owner is the live instance that
//! ranks highest for it (rendezvous hashing), so sites spread over the instances and move as
//! little as possible when one comes or goes. An unowned site is taken at once by its preferred
//! instance and, after a grace period, by any instance (the preferred one may be dead with its
//! presence key not yet expired). An owner hands a site over to a newly preferred live instance
//! by releasing it, and gives up a lease it could not renew in time, before the bucket's TTL lets
//! another take it: two owners never run a site's tracker at once unless clocks disagree by more
//! than the safety margin.

use std::collections::{BTreeMap, BTreeSet};

/// How long a lease lives without renewal (the bucket's max age): at most 3 s.
pub const LEASE_TTL_MS: i64 = 2_500;
/// How often leases are renewed and the bucket looked at.
pub const TICK_MS: i64 = 500;
/// An owner stops processing this long before its lease could have expired.
pub const SAFETY_MARGIN_MS: i64 = 500;
/// How long a site may stay unowned before an instance that is not preferred takes it.
pub const GRACE_MS: i64 = LEASE_TTL_MS;
/// How long an owner keeps a site before handing it to a newly preferred instance: joining
/// instances do not make sites bounce while presence keys settle.
pub const MIN_HOLD_MS: i64 = 2 * LEASE_TTL_MS;

/// A lease as the bucket holds it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Lease {
    pub owner: String,
    pub revision: u64,
}

/// What one look at the bucket and the store showed.
#[derive(Debug, Clone, Default)]
pub struct Observed {
    /// Every site in the store.
    pub sites: BTreeSet<i64>,
    /// Instances whose presence key is live, this one included.
    pub instances: BTreeSet<String>,
    pub leases: BTreeMap<i64, Lease>,
}

/// A lease this instance holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Held {
    pub revision: u64,
    /// When it was acquired, ms.
    pub since_ms: i64,
    /// When the bucket last confirmed it (acquired or renewed), ms.
    pub renewed_ms: i64,
}

/// What this instance remembers between looks.
#[derive(Debug, Clone, Default)]
pub struct Memory {
    pub held: BTreeMap<i64, Held>,
    /// When each site was first seen unowned, for the grace period.
    pub unowned_since: BTreeMap<i64, i64>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Action {
    /// Create the site's lease (only if absent); on success, take the site over.
    Acquire(i64),
    /// Update the lease expecting this revision.
    Renew { site: i64, revision: u64 },
    /// Delete the lease expecting this revision, and stop running the site.
    Release { site: i64, revision: u64 },
    /// Stop running the site without touching the bucket: the lease is another's, gone, or too
    /// old to trust.
    GiveUp(i64),
}

/// A stable 64-bit FNV-1a hash: every instance ranks the same way, whatever its build.
fn fnv1a(bytes: impl IntoIterator<Item = u8>) -> u64 {
    let mut hash: u64 = 0xcbf2_9ce4_8422_2325;
    for byte in bytes {
        hash ^= u64::from(byte);
        hash = hash.wrapping_mul(0x0000_0100_0000_01b3);
    }
    hash
}

/// The live instance that should own `site`; `None` without any.
pub fn preferred(site: i64, instances: &BTreeSet<String>) -> Option<&str> {
    instances
        .iter()
        .max_by_key(|instance| {
            let key = site.to_be_bytes().into_iter().chain(instance.bytes());
            (fnv1a(key), instance.as_str())
        })
        .map(String::as_str)
}

/// Whether a held lease is still safe to act on at `now_ms`.
pub fn trusted(held: &Held, now_ms: i64) -> bool {
    now_ms - held.renewed_ms < LEASE_TTL_MS - SAFETY_MARGIN_MS
}

/// What to do after looking at the bucket at `now_ms`; also updates the unowned times.
pub fn plan(me: &str, observed: &Observed, memory: &mut Memory, now_ms: i64) -> Vec<Action> {
    let mut actions = Vec::new();
    for (&site, held) in &memory.held {
        let lease = observed.leases.get(&site);
        let mine = lease.is_some_and(|l| l.owner == me && l.revision == held.revision);
        if !mine || !trusted(held, now_ms) {
            actions.push(Action::GiveUp(site));
            continue;
        }
        let revision = held.revision;
        let hand_over = preferred(site, &observed.instances).is_some_and(|p| p != me)
            && now_ms - held.since_ms >= MIN_HOLD_MS;
        if !observed.sites.contains(&site) || hand_over {
            actions.push(Action::Release { site, revision });
        } else {
            actions.push(Action::Renew { site, revision });
        }
    }
    memory
        .unowned_since
        .retain(|site, _| observed.sites.contains(site) && !observed.leases.contains_key(site));
    for &site in &observed.sites {
        if observed.leases.contains_key(&site) || memory.held.contains_key(&site) {
            continue;
        }
        let since = *memory.unowned_since.entry(site).or_insert(now_ms);
        let preferred_here = preferred(site, &observed.instances).is_none_or(|p| p == me);
        if preferred_here || now_ms - since >= GRACE_MS {
            actions.push(Action::Acquire(site));
        }
    }
    actions
}

#[cfg(test)]
mod tests {
    use super::*;

    fn instances(names: &[&str]) -> BTreeSet<String> {
        names.iter().map(|n| (*n).to_owned()).collect()
    }

    fn observed(sites: &[i64], names: &[&str], leases: &[(i64, &str, u64)]) -> Observed {
        Observed {
            sites: sites.iter().copied().collect(),
            instances: instances(names),
            leases: leases
                .iter()
                .map(|&(site, owner, revision)| {
                    (
                        site,
                        Lease {
                            owner: owner.to_owned(),
                            revision,
                        },
                    )
                })
                .collect(),
        }
    }

    fn held(revision: u64, since_ms: i64, renewed_ms: i64) -> Held {
        Held {
            revision,
            since_ms,
            renewed_ms,
        }
    }

    /// A site that `name` is preferred for among `names`.
    fn site_preferring(name: &str, names: &[&str]) -> i64 {
        let all = instances(names);
        (1..1000)
            .find(|&s| preferred(s, &all) == Some(name))
            .expect("some site prefers each instance")
    }

    #[test]
    fn preference_is_stable_and_spreads_sites_over_instances() {
        let all = instances(&["a", "b"]);
        let on_a = (1..=200)
            .filter(|&s| preferred(s, &all) == Some("a"))
            .count();
        assert!((60..=140).contains(&on_a), "{on_a} of 200 sites on a");
        assert_eq!(preferred(7, &all), preferred(7, &all.clone()));
        assert_eq!(preferred(7, &BTreeSet::new()), None);
        // A site keeps its owner when an instance it did not prefer leaves.
        let three = instances(&["a", "b", "c"]);
        for site in 1..=50 {
            let winner = preferred(site, &three).unwrap().to_owned();
            let loser = ["a", "b", "c"].into_iter().find(|n| *n != winner).unwrap();
            let mut two = three.clone();
            two.remove(loser);
            assert_eq!(preferred(site, &two), Some(winner.as_str()));
        }
    }

    #[test]
    fn the_preferred_instance_acquires_an_unowned_site_at_once_and_others_wait() {
        let names = ["a", "b"];
        let site = site_preferring("a", &names);
        let seen = observed(&[site], &names, &[]);
        let mut a = Memory::default();
        assert_eq!(plan("a", &seen, &mut a, 0), [Action::Acquire(site)]);
        let mut b = Memory::default();
        assert!(plan("b", &seen, &mut b, 0).is_empty());
        assert!(plan("b", &seen, &mut b, GRACE_MS - 1).is_empty());
        assert_eq!(plan("b", &seen, &mut b, GRACE_MS), [Action::Acquire(site)]);
    }

    #[test]
    fn a_site_owned_by_another_is_left_alone_and_its_lapse_restarts_the_grace() {
        let names = ["a", "b"];
        let site = site_preferring("a", &names);
        let mut b = Memory::default();
        assert!(
            plan(
                "b",
                &observed(&[site], &names, &[(site, "a", 4)]),
                &mut b,
                0
            )
            .is_empty()
        );
        let lapsed = observed(&[site], &names, &[]);
        assert!(plan("b", &lapsed, &mut b, 10_000).is_empty());
        assert_eq!(
            plan("b", &lapsed, &mut b, 10_000 + GRACE_MS),
            [Action::Acquire(site)]
        );
    }

    #[test]
    fn a_dead_owner_drops_out_of_the_instances_and_the_survivor_takes_over_at_once() {
        let site = site_preferring("a", &["a", "b"]);
        let mut b = Memory::default();
        let after_death = observed(&[site], &["b"], &[]);
        assert_eq!(plan("b", &after_death, &mut b, 0), [Action::Acquire(site)]);
    }

    #[test]
    fn a_held_lease_is_renewed_with_its_revision() {
        let site = site_preferring("a", &["a", "b"]);
        let mut a = Memory::default();
        a.held.insert(site, held(9, 0, 1_000));
        let seen = observed(&[site], &["a", "b"], &[(site, "a", 9)]);
        assert_eq!(
            plan("a", &seen, &mut a, 1_500),
            [Action::Renew { site, revision: 9 }]
        );
    }

    #[test]
    fn a_lease_not_renewed_in_time_is_given_up_before_it_can_expire() {
        let site = site_preferring("a", &["a"]);
        let mut a = Memory::default();
        a.held.insert(site, held(9, 0, 1_000));
        let seen = observed(&[site], &["a"], &[(site, "a", 9)]);
        let late = 1_000 + LEASE_TTL_MS - SAFETY_MARGIN_MS;
        assert_eq!(plan("a", &seen, &mut a, late), [Action::GiveUp(site)]);
        assert!(trusted(&a.held[&site], late - 1));
    }

    #[test]
    fn a_lease_someone_else_now_holds_or_that_vanished_is_given_up() {
        let site = site_preferring("a", &["a", "b"]);
        let mut a = Memory::default();
        a.held.insert(site, held(9, 0, 1_000));
        let taken = observed(&[site], &["a", "b"], &[(site, "b", 12)]);
        assert_eq!(plan("a", &taken, &mut a, 1_100), [Action::GiveUp(site)]);
        let rewritten = observed(&[site], &["a", "b"], &[(site, "a", 10)]);
        assert_eq!(plan("a", &rewritten, &mut a, 1_100), [Action::GiveUp(site)]);
        let gone = observed(&[site], &["a", "b"], &[]);
        assert_eq!(plan("a", &gone, &mut a, 1_100), [Action::GiveUp(site)]);
    }

    #[test]
    fn a_site_is_handed_to_a_newly_preferred_instance_after_the_minimum_hold() {
        let names = ["a", "b"];
        let site = site_preferring("b", &names);
        let mut a = Memory::default();
        a.held.insert(site, held(3, 0, MIN_HOLD_MS - 600));
        let seen = observed(&[site], &names, &[(site, "a", 3)]);
        assert_eq!(
            plan("a", &seen, &mut a, MIN_HOLD_MS - 100),
            [Action::Renew { site, revision: 3 }]
        );
        a.held.insert(site, held(3, 0, MIN_HOLD_MS - 100));
        assert_eq!(
            plan("a", &seen, &mut a, MIN_HOLD_MS),
            [Action::Release { site, revision: 3 }]
        );
    }

    #[test]
    fn a_deleted_site_is_released_and_never_acquired() {
        let mut a = Memory::default();
        a.held.insert(5, held(2, 0, 0));
        let seen = observed(&[], &["a"], &[(5, "a", 2)]);
        assert_eq!(
            plan("a", &seen, &mut a, 100),
            [Action::Release {
                site: 5,
                revision: 2
            }]
        );
        assert!(a.unowned_since.is_empty());
    }
}

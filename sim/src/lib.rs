//! A compliant-contact simulator for floating-base robots: ABA forward dynamics, spring-damper
//! contacts with Coulomb friction against planes, simulated sensors.
#![warn(missing_docs)]

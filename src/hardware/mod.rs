//! The hardware stage (thesis ch. 5): plans executed through a simulated Motoman UP6
//! controller that speaks MotoROS's simple_message ([`protocol`]), interpolates and servos
//! like the real one ([`controller`]), serves on loopback sockets with an explicit clock
//! ([`server`]), and checks the executed arm against a physical world the planner did not
//! fully know ([`world`]). [`client`] drives it, or any MotoROS endpoint; [`study`] is the
//! `hardware` study kind, its rows ([`row`]) summed up by [`account`] and drawn by [`report`].

pub mod account;
pub mod client;
pub mod controller;
pub mod protocol;
pub mod report;
pub mod row;
pub mod send;
pub mod serve;
pub mod server;
pub mod study;
pub mod world;

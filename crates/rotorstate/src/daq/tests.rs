mod balance;
mod sync;
mod tagged;

mod balance;
mod channels;
mod sync;
mod tagged;

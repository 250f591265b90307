mod balance;
mod channels;
mod pulse_azimuth;
mod scan_stream;
mod sync;
mod tagged;

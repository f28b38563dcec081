fn main() {
    for p in std::env::args().skip(1) {
        let s = sandswim_fitting::MidlineSeries::read_csv(std::path::Path::new(&p)).unwrap();
        let f = sandswim_fitting::fit_run(&s, &Default::default()).unwrap();
        println!("{p}: A {:.4} λ {:.4} f {:.5} v {:.4} η {:.5} len {:.3} rms {:.4}", f.amplitude_mm.value, f.wavelength_mm.value, f.frequency_hz.value, f.forward_speed_mm_s.value, f.wave_efficiency.value, f.midline_length_mm, f.residual_rms_mm);
    }
}

# expect: omega_t_radps: Field required
behavior: {schedule: [{controller: {v_f_mps: 0.05, omega_f_radps: 1.0, v_t_mps: 0.05}}]}

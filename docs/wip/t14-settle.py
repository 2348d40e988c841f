import re
def edit(p, pairs):
    s=open(p).read()
    for old,new in pairs:
        assert old in s, (p, old[:60])
        s=s.replace(old,new,1)
    open(p,'w').write(s)
R='/work/wt/t14/'
edit(R+'src/metrics.hpp',[("""  double peak_deviation, recovery_time;                            // after the last disturbance
};""","""  double peak_deviation, recovery_time;                            // after the last disturbance
  // When the step segment started and the last disturbance onset (NaN: none), both session
  // time (s): settling_time counts from segment_start, so a client can say it from the onset.
  double segment_start{std::numeric_limits<double>::quiet_NaN()};
  double disturbance_onset{std::numeric_limits<double>::quiet_NaN()};
};""")])
edit(R+'src/metrics.cpp',[("""  m.steady_state_error = e_last_;""","""  m.steady_state_error = e_last_;
  m.segment_start = t0_;
  m.disturbance_onset = t_dist_;""")])
edit(R+'server/codec.cpp',[("""              {"recovery_time", Num(m.recovery_time)}};""","""              {"recovery_time", Num(m.recovery_time)},
              {"segment_start", Num(m.segment_start)},
              {"disturbance_onset", Num(m.disturbance_onset)}};""")])

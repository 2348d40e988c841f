def edit(p, pairs):
    s=open(p).read()
    for old,new in pairs:
        assert old in s, (p, old[:60])
        s=s.replace(old,new,1)
    open(p,'w').write(s)
R='/work/wt/t14/'
edit(R+'web/js/metrics_table.js',[
("""  ['settling_time', 'settle s', 'settling time, 2 % band (s)', false],""",
 """  ['settling_time', 'settle s', 'settling time, 2 % band (s): from the set-point step, or, marked ↯, from the last disturbance onset when the axis left the band after it', false],"""),
("""          let val = v.metrics?.[a]?.[key];
          if (ang && ANGLE_AXES.has(a) && Number.isFinite(val)) val *= RAD2DEG;
          const td = this.cells[i][r][c];
          const txt = cell(val);
          if (td.textContent !== txt) {
            td.textContent = txt;
            td.classList.toggle('na', txt === '–');
          }""",
 """          const m = v.metrics?.[a];
          let val = m?.[key];
          if (ang && ANGLE_AXES.has(a) && Number.isFinite(val)) val *= RAD2DEG;
          // Settling that ended after a disturbance is counted from its onset, not from the step
          // (else a hover disturbed at 240 s reads "settle 243 s").
          let rel = false;
          if (key === 'settling_time' && Number.isFinite(val) && Number.isFinite(m?.disturbance_onset)
              && Number.isFinite(m?.segment_start) && m.segment_start + val > m.disturbance_onset) {
            val = m.segment_start + val - m.disturbance_onset;
            rel = true;
          }
          const td = this.cells[i][r][c];
          const txt = (rel ? '↯' : '') + cell(val);
          if (td.textContent !== txt) {
            td.textContent = txt;
            td.classList.toggle('na', txt === '–');
            td.classList.toggle('rel', rel);
            td.title = rel ? `${cell(val)} s after the disturbance at t = ${cell(m.disturbance_onset)} s` : '';
          }"""),
])

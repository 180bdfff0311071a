# @package _global_
# python evaluate.py experiment=realism_test realism.net=<run>/redirection_da_net.pt hydra.run.dir=D  — subjective test (thesis §6.7.6, Fig. 6.7): open the printed http://127.0.0.1:<port>/ page, pick the real eye of each pair; D/realism_responses.json, D/realism_trials.npz (the session's pairs), D/realism_analysis.json + D/realism_report.png (share of redirected eyes judged real with CI and binomial test, decision times, vs |dg|); python -m nodgaze.redirection.realism D re-makes the report
# without realism.net the redirection net is first pre-trained on synthetic pairs (redirection.*)
defaults:
  - /adaptation: default
  - /redirection: default
  - /realism: realism_schema   # the realism section: nodgaze.redirection.realism.RealismConfig (its defaults)
  - override /task: realism_test
  - override /callbacks: none
task_name: realism_test
tags: [redirection, realism]
model: null
data:
  source:
    num_subjects: 16
    samples_per_subject: 200
  val_subjects: 2
  test_subjects: 6
# realism (schema and defaults: RealismConfig): net (a state dict written by a redftadap_* /
#   redirection_da_* run; null: pre-train the net first); num_trials (the thesis: 50 pairs per participant);
#   max_head_diff_deg (a trial's real and redirected images are at the same head pose within this);
#   port (0: a free port, the URL is printed and written to D/server.json); timeout_s (stop serving after
#   this long; null: until every trial is answered)

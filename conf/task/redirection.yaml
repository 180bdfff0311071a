# Train the gaze redirection net on synthetic pairs, optionally adapt it to cfg.data (thesis §6.4).
name: redirection
fn: nodgaze.redirection.tasks.train_redirection

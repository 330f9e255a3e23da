# Issue 30, sixth probe: the shipped student's recipe (offline KL on the shipped teacher's 512
# episodes, jointly trained estimator, 3 DAgger rounds of 128 episodes) with half of each
# round's episodes led by the emergent leaders (impedance x 1-32, up to a teammate's
# stiffness through the rigid grasp) and labelled by a second privileged expert, the team
# teacher (docs/teams.md, second probe, 1,000 iterations), given as --dagger-partner-teacher.
# The pair is one privileged teacher that sees which partner holds the handle; the student
# reads only o_trans and must tell the partners apart from its own joint histories.
history: 8
objective: kl
epochs: 40
round_epochs: 15
dagger_rounds: 3
dagger_episodes: 128
dagger_partner_share: 0.5
dagger_partner_stiffness_scale_range: [1.0, 32.0]
workers: 1
eval_episodes: 0

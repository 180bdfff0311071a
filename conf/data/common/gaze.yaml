# Base of every gaze data config (not a data= choice): the DataModule and its loader settings.
_target_: nodgaze.data.GazeDataModule
on_error: raise   # raise | skip (bad records are skipped, counted and listed in the cache manifest)
split_seed: 0
batch_size: 64
num_workers: 0
pin_memory: false

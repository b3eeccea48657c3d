"""Auto-tuning: Optuna studies of controller parameters over scenario batteries."""

"""The Profiles screen: one button per profile on this device (activating one applies it), and a
name field with Create, Duplicate, Rename and Delete."""

from __future__ import annotations

from textual.app import ComposeResult
from textual.containers import Horizontal, Vertical
from textual.widgets import Button, Header, Input, Static

from app.errors import BadInput
from app.i18n import N_, _
from app.reading import commands
from app.reading.phrases import profiles_count
from app.tui.screens.base import FingerEyeScreen
from app.tui.widgets.controls import ActionButton, Column, KeyHint


class ProfilesScreen(FingerEyeScreen):
    SCREEN_ID = "profiles"
    TITLE_TEXT = N_("Profiles")

    def __init__(self) -> None:
        super().__init__()
        self._confirm_delete = ""  # the name Delete was pressed for once

    def spoken_title(self) -> str:
        n = len(self.fe_app.profiles.names())
        return _(
            "Profiles screen. {profiles} on this device, {name} in use. Activate one to use it;"
            " below them a name field with Create, Duplicate, Rename and Delete"
        ).format(profiles=profiles_count(n), name=self.fe_app.profile_name)

    def compose(self) -> ComposeResult:
        yield Header(show_clock=False, icon="")
        with Column(id="profiles-body"):
            yield Static("", id="profiles-count")
            with Vertical(id="profiles-list"):
                yield from self._buttons()
            yield Input(placeholder=_("New profile name"), id="profile-name", max_length=40)
            with Horizontal(id="profile-actions"):
                yield ActionButton(
                    _("Create"), id="profile-create", hint=_("a new profile, this name")
                )
                yield ActionButton(
                    _("Duplicate"),
                    id="profile-duplicate",
                    hint=_("the profile in use, as this name"),
                )
                yield ActionButton(_("Rename"), id="profile-rename", hint=_("the profile in use"))
                yield ActionButton(
                    _("Delete"),
                    id="profile-delete",
                    hint=_("the profile of this name, press twice"),
                )
            yield Static("", id="profiles-result")
        yield KeyHint()

    def on_mount(self) -> None:
        super().on_mount()
        self._show_count()

    def _show_count(self) -> None:
        n = len(self.fe_app.profiles.names())
        self.query_one("#profiles-count", Static).update(
            _("{profiles} on this device. Activate one to use it.").format(
                profiles=profiles_count(n)
            )
        )

    def refresh_list(self) -> None:
        self._show_count()
        box = self.query_one("#profiles-list", Vertical)
        box.remove_children()
        box.mount_all(self._buttons())

    def _buttons(self) -> list[ActionButton]:
        app = self.fe_app
        names = app.profiles.names()
        buttons = []
        for i, name in enumerate(names):
            profile = app.profiles.get(name)
            current = _(", in use") if name == app.profile_name else ""
            buttons.append(
                ActionButton(
                    f"{name}{current}",
                    hint=_("{summary}, {number} of {count}").format(
                        summary=profile.summary(), number=i + 1, count=len(names)
                    ),
                    name=name,
                    classes="profile",
                )
            )
        return buttons

    def _say(self, text: str) -> None:
        self.query_one("#profiles-result", Static).update(text)
        self.fe_app.announce(text)

    def on_input_submitted(self, event: Input.Submitted) -> None:
        event.stop()
        self._say(_("name typed: Tab to Create, Duplicate, Rename or Delete"))

    def on_button_pressed(self, event: Button.Pressed) -> None:
        button_id = event.button.id or ""
        if button_id.startswith("profile-"):
            event.stop()
            self._action(button_id.removeprefix("profile-"))
            return
        if event.button.name:
            event.stop()
            self.fe_app.use_profile(event.button.name)
            for button in self.query(".profile").results(ActionButton):
                in_use = button.name == self.fe_app.profile_name
                button.label = f"{button.name}{_(', in use') if in_use else ''}"

    def _action(self, action: str) -> None:
        app = self.fe_app
        field = self.query_one("#profile-name", Input)
        name = field.value.strip()
        clinician = app.clinician_unlocked
        try:
            if action == "create":
                new = commands.create_profile(app.profiles, name, app.current_profile(), clinician)
                text = _("created profile {name}: {summary}. Activate it to use it").format(
                    name=new.name, summary=new.summary()
                )
            elif action == "duplicate":
                new = commands.duplicate_profile(
                    app.profiles, name, app.current_profile(), clinician
                )
                text = _("duplicated {old} as {new}").format(old=app.profile_name, new=new.name)
            elif action == "rename":
                old = app.profile_name
                new = commands.rename_profile(app.profiles, app.current_profile(), name, clinician)
                app.use_profile(new.name)
                text = _("renamed {old} to {new}, in use").format(old=old, new=new.name)
            else:
                if self._confirm_delete != name.lower() or not name:
                    commands.delete_profile_check(app.profiles, name, app.profile_name)
                    self._confirm_delete = name.lower()
                    self._say(_("delete {name}? Press Delete again to delete it").format(name=name))
                    return
                gone = commands.delete_profile(app.profiles, name, app.profile_name, clinician)
                text = _("deleted profile {name}; {profiles}").format(
                    name=gone, profiles=commands.profiles_phrase(app.profiles)
                )
        except BadInput as exc:
            self._confirm_delete = ""
            self._say(f"{action}: {exc}")
            return
        self._confirm_delete = ""
        field.value = ""
        self.refresh_list()
        self._say(text)

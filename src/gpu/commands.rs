//! Command pools, buffers and fences: record, submit, wait.

use std::sync::Arc;
use std::time::Duration;

use ash::vk;

use super::device::Device;
use crate::error::{Error, Result, VkContext};

/// Long enough for a 16384² frame on a CPU device, short enough that a hang is reported.
const FENCE_TIMEOUT: Duration = Duration::from_secs(300);

/// One reusable command buffer with its own pool and fence. Each `run` records, submits and
/// waits, so resources used by the recording may be dropped once it returns.
pub struct Commands {
    pool: vk::CommandPool,
    cmd: vk::CommandBuffer,
    fence: vk::Fence,
    device: Arc<Device>,
}

impl Commands {
    pub fn new(device: &Arc<Device>, name: &str) -> Result<Commands> {
        let info = vk::CommandPoolCreateInfo::default()
            .queue_family_index(device.queue_family)
            .flags(vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER);
        // SAFETY: valid create infos on a live device; each handle is owned by `this` at once.
        let pool = unsafe { device.raw.create_command_pool(&info, None) }.vk("vkCreateCommandPool")?;
        let mut this = Commands { pool, cmd: vk::CommandBuffer::null(), fence: vk::Fence::null(), device: device.clone() };
        let alloc =
            vk::CommandBufferAllocateInfo::default().command_pool(pool).level(vk::CommandBufferLevel::PRIMARY).command_buffer_count(1);
        this.cmd = unsafe { device.raw.allocate_command_buffers(&alloc) }.vk("vkAllocateCommandBuffers")?[0];
        this.fence = unsafe { device.raw.create_fence(&vk::FenceCreateInfo::default(), None) }.vk("vkCreateFence")?;
        device.set_name(pool, &format!("{name} pool"));
        device.set_name(this.cmd, name);
        device.set_name(this.fence, &format!("{name} fence"));
        Ok(this)
    }

    /// Records with `record`, submits to the queue and waits for completion.
    pub fn run<T>(&mut self, record: impl FnOnce(&ash::Device, vk::CommandBuffer) -> Result<T>) -> Result<T> {
        let dev = &self.device.raw;
        let begin = vk::CommandBufferBeginInfo::default().flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT);
        // SAFETY: the previous submission (if any) finished: `run` always waits on the fence.
        unsafe {
            dev.reset_command_buffer(self.cmd, vk::CommandBufferResetFlags::empty()).vk("vkResetCommandBuffer")?;
            dev.begin_command_buffer(self.cmd, &begin).vk("vkBeginCommandBuffer")?;
        }
        let recorded = record(dev, self.cmd);
        // SAFETY: the buffer is recording; it is ended even when recording failed.
        let ended = unsafe { dev.end_command_buffer(self.cmd) }.vk("vkEndCommandBuffer");
        let value = recorded?;
        ended?;
        self.submit_and_wait()?;
        Ok(value)
    }

    fn submit_and_wait(&mut self) -> Result<()> {
        let dev = &self.device.raw;
        let cmds = [vk::CommandBufferSubmitInfo::default().command_buffer(self.cmd)];
        let submit = [vk::SubmitInfo2::default().command_buffer_infos(&cmds)];
        {
            let queue = self.device.queue();
            // SAFETY: the command buffer is executable and the fence unsignalled.
            unsafe { dev.queue_submit2(*queue, &submit, self.fence) }.vk("vkQueueSubmit2")?;
        }
        // SAFETY: the fence was just submitted.
        let waited = unsafe { dev.wait_for_fences(&[self.fence], true, FENCE_TIMEOUT.as_nanos() as u64) };
        match waited {
            Ok(()) => {}
            Err(vk::Result::TIMEOUT) => {
                return Err(Error::Vulkan { what: "waiting for GPU work (300 s fence timeout)", result: vk::Result::TIMEOUT })
            }
            Err(result) => return Err(Error::Vulkan { what: "vkWaitForFences", result }),
        }
        // SAFETY: the fence is signalled and no longer in use.
        unsafe { dev.reset_fences(&[self.fence]) }.vk("vkResetFences")
    }
}

impl Drop for Commands {
    fn drop(&mut self) {
        // SAFETY: `run` waits for each submission, so nothing is pending on these objects.
        unsafe {
            if self.fence != vk::Fence::null() {
                self.device.raw.destroy_fence(self.fence, None);
            }
            // Destroying the pool frees its command buffers.
            self.device.raw.destroy_command_pool(self.pool, None);
        }
    }
}
